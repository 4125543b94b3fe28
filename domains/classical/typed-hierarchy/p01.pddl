; The drone must be calibrated against the (working) rover before it can fly.
(define (problem typed-hierarchy-p01)
  (:domain typed-hierarchy)
  (:objects base site - place
            drone1 - drone
            rover1 - rover)
  (:init (at drone1 base) (free drone1)
         (at rover1 base) (free rover1))
  (:goal (at drone1 site)))
