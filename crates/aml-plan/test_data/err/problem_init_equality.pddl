(define (problem p) (:domain blocks) (:objects a b - block) (:init (= a b)) (:goal (clear a)))
