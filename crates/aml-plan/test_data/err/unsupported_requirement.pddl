(define (domain d)
  (:requirements :strips :conditional-effects)
  (:predicates (p)))
