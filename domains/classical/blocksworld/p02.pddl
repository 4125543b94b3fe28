; Three blocks, c sits on a; build the tower a-on-b-on-c (Sussman's anomaly):
; the goals cannot be reached one after the other without undoing work.
(define (problem blocksworld-p02)
  (:domain blocksworld)
  (:objects a b c - block)
  (:init (on c a) (ontable a) (ontable b)
         (clear c) (clear b)
         (handempty))
  (:goal (and (on a b) (on b c))))
