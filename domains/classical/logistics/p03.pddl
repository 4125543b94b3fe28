; Two cities: door to door, truck - airplane - truck.
(define (problem logistics-p03)
  (:domain logistics)
  (:objects north south - city
            north-airport south-airport - airport
            north-depot south-depot - location
            north-truck south-truck - truck
            plane1 - airplane
            pkg1 - package)
  (:init (in-city north-airport north) (in-city north-depot north)
         (in-city south-airport south) (in-city south-depot south)
         (at north-truck north-depot) (at south-truck south-airport)
         (at plane1 north-airport)
         (at pkg1 north-depot))
  (:goal (at pkg1 south-depot)))
