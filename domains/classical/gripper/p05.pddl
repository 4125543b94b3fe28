; Three rooms and crossing deliveries: balls 1 and 2 go from room a to room c,
; ball 3 goes from room c to room b, ball 4 from room b to room a.
(define (problem gripper-p05)
  (:domain gripper)
  (:objects rooma roomb roomc - room
            ball1 ball2 ball3 ball4 - ball
            left right - gripper)
  (:init (robot-at rooma) (free left) (free right)
         (ball-at ball1 rooma) (ball-at ball2 rooma)
         (ball-at ball3 roomc) (ball-at ball4 roomb))
  (:goal (and (ball-at ball1 roomc) (ball-at ball2 roomc)
              (ball-at ball3 roomb) (ball-at ball4 rooma))))
