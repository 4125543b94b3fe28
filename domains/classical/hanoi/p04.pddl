; Four discs: d4 and d1 on the left peg, d3 and d2 on the middle peg; stack them all on the right peg.
(define (problem hanoi-p04)
  (:domain hanoi)
  (:objects d1 d2 d3 d4 - disc
            left middle right - peg)
  (:init (smaller d1 d2) (smaller d1 d3) (smaller d1 d4) (smaller d1 left)
         (smaller d1 middle) (smaller d1 right) (smaller d2 d3) (smaller d2 d4)
         (smaller d2 left) (smaller d2 middle) (smaller d2 right) (smaller d3 d4)
         (smaller d3 left) (smaller d3 middle) (smaller d3 right) (smaller d4 left)
         (smaller d4 middle) (smaller d4 right)
         (on d4 left) (on d1 d4) (clear d1) (on d3 middle) (on d2 d3) (clear d2) (clear right))
  (:goal (and (on d4 right) (on d3 d4) (on d2 d3) (on d1 d2))))
