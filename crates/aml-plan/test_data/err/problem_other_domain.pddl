(define (problem p) (:domain logistics) (:objects a - block) (:init) (:goal (clear a)))
