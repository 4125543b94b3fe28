; Move the green box anywhere into region2. The two taller boxes beside it block its top grasp.
(define (problem unpack-green)
  (:domain unpack)
  (:objects
    green blue red - box
    region1 region2 - region
    pz - direction)                       ; top grasps only, as in the paper
  (:init (handempty))
  (:goal (exists (?l - location) (and (in ?l region2) (at green ?l)))))
