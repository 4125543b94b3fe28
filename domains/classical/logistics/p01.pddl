; One city: the truck fetches a package from the post office to the airport.
(define (problem logistics-p01)
  (:domain logistics)
  (:objects town - city
            town-airport - airport
            town-post - location
            truck1 - truck
            pkg1 - package)
  (:init (in-city town-airport town) (in-city town-post town)
         (at truck1 town-airport) (at pkg1 town-post))
  (:goal (at pkg1 town-airport)))
