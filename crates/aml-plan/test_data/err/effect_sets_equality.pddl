(define (domain d)
  (:predicates (p ?x))
  (:action a :parameters (?x) :precondition (p ?x) :effect (= ?x ?x)))
