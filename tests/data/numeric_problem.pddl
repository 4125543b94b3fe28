(define (problem count-to-three) (:domain counters)
  (:init (= (count) 0))
  (:goal (done)))
