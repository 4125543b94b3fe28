; UNSOLVABLE: the only key to the office door lies inside the office.  A planner
; that ignored (not (locked ?d)) would walk straight in.
(define (problem negation-unsolvable)
  (:domain negation)
  (:objects hall office - room
            d1 - door
            k1 - key)
  (:init (robot-in hall)
         (links d1 hall office) (links d1 office hall)
         (locked d1) (fits k1 d1) (key-in k1 office))
  (:goal (robot-in office)))
