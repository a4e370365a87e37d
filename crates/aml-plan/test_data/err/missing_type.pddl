(define (domain d)
  (:requirements :typing)
  (:predicates (p ?x -))
)
