; The door to the office is locked; its key lies in the hall with the robot.
(define (problem negation-p01)
  (:domain negation)
  (:objects hall office - room
            d1 - door
            k1 - key)
  (:init (robot-in hall)
         (links d1 hall office) (links d1 office hall)
         (locked d1) (fits k1 d1) (key-in k1 hall))
  (:goal (robot-in office)))
