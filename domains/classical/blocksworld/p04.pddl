; Five blocks in two towers (b-on-a, e-on-d-on-c); the arm starts holding nothing.
; Goal: two new towers, c-on-a-on-e and d-on-b.
(define (problem blocksworld-p04)
  (:domain blocksworld)
  (:objects a b c d e - block)
  (:init (ontable a) (on b a) (clear b)
         (ontable c) (on d c) (on e d) (clear e)
         (handempty))
  (:goal (and (on c a) (on a e) (on d b))))
