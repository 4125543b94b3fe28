; Build the tower a-b-c (a at the bottom, c on top) in region2. c starts on a.
(define (problem stack-abc)
  (:domain stack)
  (:objects
    a b c - box
    region1 region2 top-a top-b top-c - region
    pz - direction)                       ; top grasps only
  (:init (handempty) (surface top-a a) (surface top-b b) (surface top-c c))
  (:goal (and (exists (?l - location) (and (in ?l region2) (at a ?l)))
              (exists (?l - location) (and (in ?l top-a) (at b ?l)))
              (exists (?l - location) (and (in ?l top-b) (at c ?l))))))
