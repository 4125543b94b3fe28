; Two loose blocks: put a onto b.
(define (problem blocksworld-p01)
  (:domain blocksworld)
  (:objects a b c - block)
  (:init (ontable a) (ontable b) (ontable c)
         (clear a) (clear b) (clear c)
         (handempty))
  (:goal (on a b)))
