; Two locked doors in a row, hall - office - lab.  The key of the second door lies
; in the office; the robot must put down the first key to take the second one.
(define (problem negation-p02)
  (:domain negation)
  (:objects hall office lab - room
            d1 d2 - door
            k1 k2 - key)
  (:init (robot-in hall)
         (links d1 hall office) (links d1 office hall)
         (links d2 office lab) (links d2 lab office)
         (locked d1) (locked d2)
         (fits k1 d1) (fits k2 d2)
         (key-in k1 hall) (key-in k2 office))
  (:goal (robot-in lab)))
