(define (problem p) (:domain blocks) (:objects a - block) (:init (clear a)))
