; A predicate list never closed.
(define (domain d)
  (:predicates (p ?x)
