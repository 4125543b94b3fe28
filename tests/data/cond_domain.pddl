(define (domain conflict)
  (:requirements :strips :conditional-effects)
  (:predicates (p) (q) (g))
  (:action a
    :parameters ()
    :precondition (and)
    :effect (and (g) (not (p)) (when (q) (p))))
  (:action b
    :parameters ()
    :precondition (and)
    :effect (not (q))))
