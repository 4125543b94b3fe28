; Three cities, two airplanes, two packages: one package goes to a depot, the other
; between two other airports.
(define (problem logistics-p05)
  (:domain logistics)
  (:objects east west centre - city
            east-airport west-airport centre-airport - airport
            east-depot west-depot - location
            east-truck west-truck - truck
            plane1 plane2 - airplane
            pkg1 pkg2 - package)
  (:init (in-city east-airport east) (in-city east-depot east)
         (in-city west-airport west) (in-city west-depot west)
         (in-city centre-airport centre)
         (at east-truck east-depot) (at west-truck west-airport)
         (at plane1 centre-airport) (at plane2 west-airport)
         (at pkg1 east-depot) (at pkg2 centre-airport))
  (:goal (and (at pkg1 west-depot) (at pkg2 east-airport))))
