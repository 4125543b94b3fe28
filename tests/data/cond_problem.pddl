(define (problem conflict1) (:domain conflict)
  (:init (p) (q))
  (:goal (and (g) (p))))
