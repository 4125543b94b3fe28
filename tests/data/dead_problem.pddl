(define (problem dead1) (:domain dead) (:init) (:goal (done)))
