(define (domain d)
  (:predicates (p ?x))
  (:action a :parameters (?x) :precondition (q ?x) :effect (p ?x)))
