; Five blocks in one tall tower e-on-d-on-c-on-b-on-a (a at the bottom).
; Goal: d on a and e on c; almost the whole tower has to come apart first.
(define (problem blocksworld-p05)
  (:domain blocksworld)
  (:objects a b c d e - block)
  (:init (ontable a) (on b a) (on c b) (on d c) (on e d) (clear e)
         (handempty))
  (:goal (and (on d a) (on e c))))
