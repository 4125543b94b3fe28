; A part and a tool have to go down the road base - ridge - site.  Only the heavy
; rover can lift the part; the plain rover takes the tool.
(define (problem typed-hierarchy-p03)
  (:domain typed-hierarchy)
  (:objects base ridge site - place
            rover1 - rover
            heavy1 - heavy-rover
            wrench1 - tool
            beam1 - part)
  (:init (road base ridge) (road ridge base) (road ridge site) (road site ridge)
         (at rover1 base) (free rover1)
         (at heavy1 base) (free heavy1)
         (at wrench1 base) (at beam1 base))
  (:goal (and (at beam1 site) (at wrench1 site))))
