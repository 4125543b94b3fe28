(define (problem lamps3) (:domain lamps)
  (:objects l1 l2 l3 - lamp s1 s2 - switch)
  (:init (wired s1 l1) (wired s2 l2) (wired master l3) (wired master l2) (broken l1))
  (:goal (and (all-done) (on l1))))
