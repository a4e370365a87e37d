(define (problem p) (:domain blocks) (:objects a - ball) (:init) (:goal (clear a)))
