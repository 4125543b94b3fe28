(define (domain counters)
  (:requirements :strips :numeric-fluents)
  (:predicates (done))
  (:functions (count))
  (:action inc
    :parameters ()
    :precondition (< (count) 3)
    :effect (increase (count) 1))
  (:action finish
    :parameters ()
    :precondition (>= (count) 3)
    :effect (done)))
