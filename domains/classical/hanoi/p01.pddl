; Two discs, left peg to right peg.
(define (problem hanoi-p01)
  (:domain hanoi)
  (:objects d1 d2 - disc
            left middle right - peg)
  (:init (smaller d1 d2) (smaller d1 left) (smaller d1 middle) (smaller d1 right)
         (smaller d2 left) (smaller d2 middle) (smaller d2 right)
         (on d2 left) (on d1 d2) (clear d1) (clear middle) (clear right))
  (:goal (and (on d2 right) (on d1 d2))))
