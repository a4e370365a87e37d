(define (problem p) (:domain blocks) (:objects a - block) (:init) (:goal (clear ?x)))
