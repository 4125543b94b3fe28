(define (domain dead)
  (:requirements :strips :negative-preconditions)
  (:predicates (done))
  (:action a :parameters () :precondition (not (done)) :effect (done)))
