; The plain rover is broken; the only working rover is a heavy rover, which is a
; rover too, so it can serve as the drone's calibration peer.  The drone then
; flies a wrench to the site.  (A planner that did not count heavy rovers as rovers
; would first have to repair rover1: one action more.)
(define (problem typed-hierarchy-p02)
  (:domain typed-hierarchy)
  (:objects base site - place
            drone1 - drone
            rover1 - rover
            heavy1 - heavy-rover
            wrench1 - tool)
  (:init (at drone1 base) (free drone1)
         (at rover1 base) (free rover1) (broken rover1)
         (at heavy1 site) (free heavy1)
         (at wrench1 base))
  (:goal (at wrench1 site)))
