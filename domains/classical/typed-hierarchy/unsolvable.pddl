; UNSOLVABLE: the rover needs a calibration peer that is a rover other than
; itself, and the only other robot is a drone.  A planner that ignored the
; equality, or let ?peer range over all robots, would find a one-step plan.
(define (problem typed-hierarchy-unsolvable)
  (:domain typed-hierarchy)
  (:objects base - place
            rover1 - rover
            drone1 - drone)
  (:init (at rover1 base) (free rover1)
         (at drone1 base) (free drone1))
  (:goal (calibrated rover1)))
