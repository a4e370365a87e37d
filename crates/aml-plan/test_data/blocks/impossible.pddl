; A block on itself: the relaxation reaches it, no plan does.
(define (problem impossible)
  (:domain blocks)
  (:objects a b - block)
  (:init (ontable a) (ontable b) (clear a) (clear b) (handempty))
  (:goal (on a a)))
