; The blocks world of the textbook's Figs. 10.1 and 10.13: C on A, A and B on the table;
; the goal ON(B, C) and ON(A, B). Its plan: UNSTACK(C, A), PUTDOWN(C), PICKUP(B), STACK(B, C),
; PICKUP(A), STACK(A, B).
(define (problem sussman)
  (:domain blocks)
  (:objects a b c - block)
  (:init (on c a) (ontable a) (ontable b) (clear c) (clear b) (handempty))
  (:goal (and (on b c) (on a b))))
