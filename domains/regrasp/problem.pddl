; Put the parcel on top of the shelf. It stands under the shelf board, which blocks a grasp from above.
(define (problem regrasp-shelf)
  (:domain regrasp)
  (:objects
    parcel - box
    start shelf - region
    px nx py ny pz - direction)           ; the five grasp directions: +x -x +y -y +z
  (:init (handempty))
  (:goal (exists (?l - location) (and (in ?l shelf) (at parcel ?l)))))
