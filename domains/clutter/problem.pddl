; Move the target out of the middle of the block into region2.
(define (problem clutter-target)
  (:domain clutter)
  (:objects
    target n s e w ne nw se sw - box
    region1 region2 - region
    pz - direction)                       ; top grasps only
  (:init (handempty))
  (:goal (exists (?l - location) (and (in ?l region2) (at target ?l)))))
