; One ball to carry from room a to room b.
(define (problem gripper-p01)
  (:domain gripper)
  (:objects rooma roomb - room
            ball1 - ball
            left right - gripper)
  (:init (robot-at rooma) (free left) (free right)
         (ball-at ball1 rooma))
  (:goal (and (ball-at ball1 roomb))))
