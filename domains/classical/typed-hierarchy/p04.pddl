; Both rovers are broken.  The drone, uncalibrated and so grounded, can still pick
; up the wrench and repair the heavy rover where they stand; the heavy rover then
; hauls the part down the road.
(define (problem typed-hierarchy-p04)
  (:domain typed-hierarchy)
  (:objects base ridge site - place
            drone1 - drone
            rover1 - rover
            heavy1 - heavy-rover
            wrench1 - tool
            beam1 - part)
  (:init (road base ridge) (road ridge base) (road ridge site) (road site ridge)
         (at drone1 base) (free drone1)
         (at rover1 site) (free rover1) (broken rover1)
         (at heavy1 base) (free heavy1) (broken heavy1)
         (at wrench1 base) (at beam1 base))
  (:goal (at beam1 site)))
