; Two balls: one in each hand, a single trip.
(define (problem gripper-p02)
  (:domain gripper)
  (:objects rooma roomb - room
            ball1 ball2 - ball
            left right - gripper)
  (:init (robot-at rooma) (free left) (free right)
         (ball-at ball1 rooma) (ball-at ball2 rooma))
  (:goal (and (ball-at ball1 roomb) (ball-at ball2 roomb))))
