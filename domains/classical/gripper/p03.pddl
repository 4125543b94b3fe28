; Three balls: two trips, the robot has to come back for the third.
(define (problem gripper-p03)
  (:domain gripper)
  (:objects rooma roomb - room
            ball1 ball2 ball3 - ball
            left right - gripper)
  (:init (robot-at rooma) (free left) (free right)
         (ball-at ball1 rooma) (ball-at ball2 rooma) (ball-at ball3 rooma))
  (:goal (and (ball-at ball1 roomb) (ball-at ball2 roomb) (ball-at ball3 roomb))))
