; Put the parcel into the slot on the shelf. It stands under the shelf board, which blocks a grasp from above;
; the slot's walls block a grasp from a side: the parcel has to be put down and grasped again.
(define (problem regrasp-shelf)
  (:domain regrasp)
  (:objects
    parcel - box
    start bench shelf - region
    px nx py ny pz - direction)           ; the five grasp directions: +x -x +y -y +z
  (:init (handempty))
  (:goal (exists (?l - location) (and (in ?l shelf) (at parcel ?l)))))
