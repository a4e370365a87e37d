(define (problem p) (:domain blocks) (:objects a - block) (:init (clear a) (ontable z)) (:goal (clear a)))
