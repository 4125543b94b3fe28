; UNSOLVABLE: the goal puts the larger disc d2 on the smaller d1, which the static
; (smaller ?d ?p) facts forbid; the goal also asks for d1 on the right peg.
(define (problem hanoi-unsolvable)
  (:domain hanoi)
  (:objects d1 d2 - disc
            left middle right - peg)
  (:init (smaller d1 d2) (smaller d1 left) (smaller d1 middle) (smaller d1 right)
         (smaller d2 left) (smaller d2 middle) (smaller d2 right)
         (on d2 left) (on d1 d2) (clear d1) (clear middle) (clear right))
  (:goal (and (on d1 right) (on d2 d1))))
