; Turn a four-block tower upside down: d-on-c-on-b-on-a becomes a-on-b-on-c-on-d.
(define (problem blocksworld-p03)
  (:domain blocksworld)
  (:objects a b c d - block)
  (:init (ontable a) (on b a) (on c b) (on d c)
         (clear d)
         (handempty))
  (:goal (and (on a b) (on b c) (on c d))))
