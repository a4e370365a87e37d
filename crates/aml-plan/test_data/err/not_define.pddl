(domain d (:predicates (p)))
