; UNSOLVABLE: a block can never be stacked on itself, since holding ?x
; deletes (clear ?x) and stack needs both (holding ?x) and (clear ?y).
(define (problem blocksworld-unsolvable)
  (:domain blocksworld)
  (:objects a b - block)
  (:init (ontable a) (ontable b) (clear a) (clear b) (handempty))
  (:goal (on a a)))
