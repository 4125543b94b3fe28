; Three discs spread over the pegs (d3 left, d2 middle, d1 right); stack them all on the middle peg.
(define (problem hanoi-p03)
  (:domain hanoi)
  (:objects d1 d2 d3 - disc
            left middle right - peg)
  (:init (smaller d1 d2) (smaller d1 d3) (smaller d1 left) (smaller d1 middle)
         (smaller d1 right) (smaller d2 d3) (smaller d2 left) (smaller d2 middle)
         (smaller d2 right) (smaller d3 left) (smaller d3 middle) (smaller d3 right)
         (on d3 left) (clear d3) (on d2 middle) (clear d2) (on d1 right) (clear d1))
  (:goal (and (on d3 middle) (on d2 d3) (on d1 d2))))
