; Two cities: the airplane waits at the wrong airport and must fly over first.
(define (problem logistics-p02)
  (:domain logistics)
  (:objects north south - city
            north-airport south-airport - airport
            plane1 - airplane
            pkg1 - package)
  (:init (in-city north-airport north) (in-city south-airport south)
         (at plane1 south-airport) (at pkg1 north-airport))
  (:goal (at pkg1 south-airport)))
