; Logistics: packages travel between cities.  Trucks move between the locations
; of one city; airplanes fly between airports (an airport is a location).
; Loading and unloading work for any vehicle, so those actions take the
; supertype `vehicle`; driving and flying take the subtypes.
(define (domain logistics)
  (:requirements :strips :typing)
  (:types truck airplane - vehicle
          package vehicle - physobj
          airport - location
          physobj location city - object)
  (:predicates
    (at ?o - physobj ?l - location)       ; ?o stands at ?l
    (in ?p - package ?v - vehicle)        ; ?p is loaded in ?v
    (in-city ?l - location ?c - city))    ; static: ?l belongs to city ?c

  (:action load
    :parameters (?p - package ?v - vehicle ?l - location)
    :precondition (and (at ?v ?l) (at ?p ?l))
    :effect (and (in ?p ?v) (not (at ?p ?l))))

  (:action unload
    :parameters (?p - package ?v - vehicle ?l - location)
    :precondition (and (at ?v ?l) (in ?p ?v))
    :effect (and (at ?p ?l) (not (in ?p ?v))))

  (:action drive
    :parameters (?t - truck ?from - location ?to - location ?c - city)
    :precondition (and (at ?t ?from) (in-city ?from ?c) (in-city ?to ?c))
    :effect (and (at ?t ?to) (not (at ?t ?from))))

  (:action fly
    :parameters (?a - airplane ?from - airport ?to - airport)
    :precondition (at ?a ?from)
    :effect (and (at ?a ?to) (not (at ?a ?from)))))
