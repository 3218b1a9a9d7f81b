:- module(classification,
    [ body_kind/3,             % ?Scene, ?Body, ?Kind
      friction_force/3,        % +Scene, +Body, -Newtons
      classify/5               % +Scene, +Footprints, +Body, -Class, -Knowledge
    ]).
/** <module> Classification of the rigid bodies (the paper's B_fixed, B_free, B_co)

A body's kind is fixed by the scene and this robot: `fixed` (op:FixedBody), `immovable` (an
op:MovableBody whose floor friction force mu m g exceeds the robot's force bound, so for this
robot it is an obstacle) or `movable`. The class of a movable body depends on the state: an
op:FreelyMovableBody while all four push directions are available, an
op:ConstraintOrientedMovableBody otherwise. Fixed and immovable bodies are of class
op:FixedBody.
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(apply)).
:- use_module(library(assoc)).
:- use_module(library(lists)).
:- use_module(scene_kb).
:- use_module(mregions).

%! body_kind(?Scene, ?Body, ?Kind) is nondet.
%  Kind is `fixed`, `immovable` or `movable` (see the module header), in the scene's body order;
%  the kinds are found once per load of the scene (body_kinds/2), and a named body's kind is
%  looked up in an AVL tree of them (a list took time in the number of bodies per lookup, and
%  the knowledge of a scene of 10^4 bodies looks up every one).
body_kind(Scene, Body, Kind) :-
    (   nonvar(Body)
    ->  scene_derived(Scene, body_kind_tree, Tree),
        get_assoc(Body, Tree, Kind)
    ;   scene_derived(Scene, body_kinds, Kinds),
        member(Body-Kind, Kinds)
    ).

%  body_kind_tree(+Scene, -Tree): the AVL tree Body -> Kind of body_kinds/2.
body_kind_tree(Scene, Tree) :-
    scene_derived(Scene, body_kinds, Kinds),
    list_to_assoc(Kinds, Tree).

%  body_kinds(+Scene, -Kinds): Body-Kind for every body of Scene, in the scene's order.
body_kinds(Scene, Kinds) :-
    findall(Body-Kind,
            ( body(Scene, Body, Declared),
              (   Declared == fixed -> Kind = fixed
              ;   friction_force(Scene, Body, F),
                  robot_max_force(Scene, Max),
                  F > Max
              ->  Kind = immovable
              ;   Kind = movable
              ) ),
            Kinds).

%! friction_force(+Scene, +Body, -Newtons) is semidet.
%  The floor friction force mu m g that a push of movable Body must overcome.
friction_force(Scene, Body, F) :-
    body_mass(Scene, Body, M),
    body_friction(Scene, Body, Mu),
    gravity(Scene, G),
    F is Mu * M * G.

%! classify(+Scene, +Footprints, +Body, -Class, -Knowledge) is det.
%
%  The class of Body in the state of Footprints and what it rests on:
%  `knowledge(Immovable, PushDirections, MRegions)` with Immovable `true`/`false`, the active push
%  directions in the order of push_direction/1, and the mRegions (`[]` for fixed and immovable
%  bodies, which are not pushed).
classify(Scene, Footprints, Body, Class, knowledge(Immovable, Directions, MRegions)) :-
    body_kind(Scene, Body, Kind),
    (   Kind == movable
    ->  Immovable = false,
        body_mregions(Scene, Footprints, Body, MRegions),
        active_directions(MRegions, Directions),
        (   Directions = [_, _, _, _]
        ->  Class = 'FreelyMovableBody'
        ;   Class = 'ConstraintOrientedMovableBody'
        )
    ;   Class = 'FixedBody',
        ( Kind == immovable -> Immovable = true ; Immovable = false ),
        Directions = [],
        MRegions = []
    ).

%  active_directions(+MRegions, -Directions): the directions of the active mRegions, in order.
active_directions([], []).
active_directions([mregion(D, _, Active, _, _)|MRegions], Directions) :-
    (   Active == true
    ->  Directions = [D|Directions1]
    ;   Directions = Directions1
    ),
    active_directions(MRegions, Directions1).
