; Both rovers are broken, in different places.  The drone repairs the rover at the
; base, is calibrated against it, flies to the ridge and repairs the heavy rover,
; which then hauls the part to the site; the drone must end at the site as well.
(define (problem typed-hierarchy-p05)
  (:domain typed-hierarchy)
  (:objects base ridge site - place
            drone1 - drone
            rover1 - rover
            heavy1 - heavy-rover
            wrench1 - tool
            beam1 - part)
  (:init (road base ridge) (road ridge base) (road ridge site) (road site ridge)
         (at drone1 base) (free drone1)
         (at rover1 base) (free rover1) (broken rover1)
         (at heavy1 ridge) (free heavy1) (broken heavy1)
         (at wrench1 base) (at beam1 ridge))
  (:goal (and (at beam1 site) (at drone1 site))))
