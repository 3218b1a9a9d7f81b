:- module(classification,
    [ body_kind/3,             % ?Scene, ?Body, ?Kind
      friction_force/3,        % +Scene, +Body, -Newtons
      travel_obstacles/2,      % +Scene, -Obstacles
      chain_push/6,            % +Scene, +Footprints, +Footprint, +Direction, +Static, -Push
      pose_travels/3,          % +Scene, +Footprint, -Travels
      classify/5,              % +Scene, +Footprints, +Body, -Class, -Knowledge
      remember/5               % +Counter, +Spare, +Scene, :Forget, :Fact
    ]).
/** <module> Classification of the rigid bodies (the paper's B_fixed, B_free, B_co)

A body's kind is fixed by the scene and this robot: `fixed` (op:FixedBody), `immovable` (an
op:MovableBody whose floor friction force mu m g exceeds the robot's force bound), `jammed` (an
op:MovableBody that no push can move from where the scene put it: along every allowed push
direction either the push has no travel before a fixed or immovable body or the workspace edge,
or its mRegion lies in such a body or outside the workspace) or `movable`. Immovable and jammed
bodies are obstacles for this robot: they keep their scene pose, since nothing can move them.

A push carries along the movable bodies its body meets, and they the ones they meet: a chain,
whose floor friction adds up. The push stops where the chain's friction would exceed the robot's
force bound, at the body that would make it so (chain_push/6), or where any member of the chain
meets what never moves or the workspace edge: the travel the robot can achieve, not the one a
push alone would have in an empty floor.

The class of a movable body depends on the state: an op:FreelyMovableBody while all four push
directions are available, an op:ConstraintOrientedMovableBody otherwise. Fixed, immovable and
jammed bodies are of class op:FixedBody.

A push's travel depends on the pushed body's pose alone (what stops it never moves), so the
travels of the poses seen are kept (travel_memo_/5): in a planner's states most bodies stand where
they stood in the state before. The memo is the process's, shared by its threads, and bounded
(memo_limit/3): kept per thread, a service's eight threads each filled a memo of its own
with the poses its clients sent, megabytes that only grew.
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(aggregate)).
:- use_module(library(apply)).
:- use_module(library(assoc)).
:- use_module(library(lists)).
:- use_module(scene_kb).
:- use_module(mregions).
:- use_module(push_effects).
:- use_module(rectangles).

:- dynamic travel_memo_/5.

:- meta_predicate remember(+, +, +, :, :).

%! memo_limit(+Scene, +Spare, -Limit) is det.
%  The most facts a memo of the process (remember/5) holds before it forgets them all, when a
%  fact about a body of Scene is added: room for the scene's movable bodies twice over (the
%  knowledge of one state asks for all of them) and for Spare facts more.
memo_limit(Scene, Spare, Limit) :-
    scene_derived(Scene, movable_count, Movable),
    Limit is Spare + 2 * Movable.

%  travel_memo_spare(-Poses): the spare room of the travel memo, in poses.
travel_memo_spare(4096).

movable_count(Scene, Count) :-
    aggregate_all(count, body(Scene, _, movable), Count).

%  memo_full(+Scene, +Spare, +Size): a memo of Size facts is at its limit (the limit is only
%  worked out once Size is past the spare room).
memo_full(Scene, Spare, Size) :-
    Size >= Spare,
    memo_limit(Scene, Spare, Limit),
    Size >= Limit.

%! body_kind(?Scene, ?Body, ?Kind) is nondet.
%  Kind is `fixed`, `immovable`, `jammed` or `movable` (see the module header), in the scene's
%  body order; the kinds are found once per load of the scene (body_kinds/2), and a named body's
%  kind is looked up in an AVL tree of them (a list took time in the number of bodies per lookup,
%  and the knowledge of a scene of 10^4 bodies looks up every one).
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

%  body_kinds(+Scene, -Kinds): Body-Kind for every body of Scene, in the scene's order. Jammed
%  is judged against the fixed and immovable bodies (a body held only by jammed ones is not).
body_kinds(Scene, Kinds) :-
    findall(Body-Kind, ( body(Scene, Body, Declared), force_kind(Scene, Body, Declared, Kind) ),
            ForceKinds),
    scene_footprints(Scene, Footprints),
    obstacles_of(ForceKinds, Footprints, [fixed, immovable], Obstacles),
    scene_workspace(Scene, Workspace),
    obstacle_index(Obstacles, Workspace, Index),
    maplist(jam_kind(Scene, Index, Workspace), ForceKinds, Footprints, Kinds).

force_kind(_, _, fixed, fixed) :- !.
force_kind(Scene, Body, movable, Kind) :-
    friction_force(Scene, Body, F),
    robot_max_force(Scene, Max),
    ( F > Max -> Kind = immovable ; Kind = movable ).

%  jam_kind(+Scene, +Index, +Workspace, +ForceKind, +Footprint, -Kind): the footprints are in
%  the order of the kinds, the scene's body order.
jam_kind(Scene, Index, Workspace, Body-Kind0, Footprint, Body-Kind) :-
    (   Kind0 == movable,
        \+ can_move(Scene, Footprint, Index, Workspace)
    ->  Kind = jammed
    ;   Kind = Kind0
    ).

%  can_move(+Scene, +Footprint, +Index, +Workspace): some push has travel and an mRegion that
%  no obstacle of Index occupies (other movable bodies could be pushed out of it).
can_move(Scene, Footprint, Index, Workspace) :-
    Footprint = fp(Body, _, _, _),
    mregion_reach(Scene, Footprint, Around),
    indexed_obstacles(Index, Around, Near),
    body_mregions(Scene, [Footprint|Near], Body, MRegions),
    member(mregion(D, _, true, _, _), MRegions),
    push_travel(Footprint, D, Index, Workspace, Travel, _),
    useful_push(true, Travel, true), !.

scene_footprints(Scene, Footprints) :-
    robot_start(Scene, X, Y, Yaw),
    footprints(Scene, state(robot(X, Y, Yaw), []), Footprints).

scene_workspace(Scene, bbox(X0, Y0, X1, Y1)) :-
    workspace(Scene, X0, Y0, X1, Y1).

%  obstacles_of(+Kinds, +Footprints, +Of, -Obstacles): the footprints of the bodies whose kind
%  is one of Of.
obstacles_of([], [], _, []).
obstacles_of([_-Kind|Kinds], [Footprint|Footprints], Of, Obstacles) :-
    (   memberchk(Kind, Of)
    ->  Obstacles = [Footprint|Obstacles1]
    ;   Obstacles = Obstacles1
    ),
    obstacles_of(Kinds, Footprints, Of, Obstacles1).

%! travel_obstacles(+Scene, -Index) is det.
%  The bodies that stop a push (fixed, immovable and jammed bodies, at their scene poses) as a
%  push_effects:obstacle_index/3, made once per load of the scene.
travel_obstacles(Scene, Index) :-
    scene_derived(Scene, obstacle_footprints, Index).

obstacle_footprints(Scene, Index) :-
    scene_derived(Scene, body_kinds, Kinds),
    scene_footprints(Scene, Footprints),
    obstacles_of(Kinds, Footprints, [fixed, immovable, jammed], Obstacles),
    scene_workspace(Scene, Workspace),
    obstacle_index(Obstacles, Workspace, Index).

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
%  `knowledge(Kind, PushDirections, MRegions, Pushes)` with Kind as body_kind/3, the active push
%  directions in the order of push_direction/1, the mRegions (mregions:body_mregions/4) and per
%  direction `push(Travel, StoppedBy, Useful)` (push_effects.pl), in the same order. Fixed,
%  immovable and jammed bodies are not pushed: no directions, mRegions or pushes.
classify(Scene, Footprints, Body, Class, knowledge(Kind, Directions, MRegions, Pushes)) :-
    body_kind(Scene, Body, Kind),
    (   Kind == movable
    ->  body_mregions(Scene, Footprints, Body, MRegions),
        active_directions(MRegions, Directions),
        (   Directions = [_, _, _, _]
        ->  Class = 'FreelyMovableBody'
        ;   Class = 'ConstraintOrientedMovableBody'
        ),
        body_footprint(Footprints, Body, Footprint),
        pose_travels(Scene, Footprint, Travels),
        push_directions_list(All),
        maplist(chain_push(Scene, Footprints, Footprint), All, Travels, Chains),
        maplist(push_of, MRegions, Chains, Pushes)
    ;   Class = 'FixedBody',
        Directions = [],
        MRegions = [],
        Pushes = []
    ).

push_directions_list(Directions) :-
    findall(D, push_direction(D), Directions).

push_of(mregion(_, _, Active, _, _), chain(Travel, By, Chain, Force),
        push(Travel, By, Useful, Chain, Force)) :-
    useful_push(Active, Travel, Useful).

%! chain_push(+Scene, +Footprints, +Footprint, +Direction, +Static, -Push) is det.
%
%  The push along Direction of the body of Footprint in the state of Footprints (a list, index or
%  view of mregions.pl), Static = Travel-StoppedBy its travel against what never moves
%  (push_effects:push_travel/6): Push = chain(Travel, StoppedBy, Chain, Force), Chain the movable
%  bodies it carries along, in the order it meets them, and Force the floor friction of the
%  pushed body and Chain together (N). StoppedBy is `body(B)` or `workspace_edge` as in
%  push_travel/6; a movable B is the body whose friction the chain could not take on. Bodies met
%  at the same distance join in the state's order.
chain_push(Scene, Footprints, Footprint, Direction, Travel0-By0, chain(Travel, By, Chain, Force)) :-
    Footprint = fp(Body, Pose, _, _),
    pose_frame(Pose, Frame),
    frame_axis(Frame, Direction, Unit),
    friction_force(Scene, Body, F0),
    robot_max_force(Scene, Max),
    Sweep = sweep(Scene, Footprints, Unit, Max),
    grow_chain(Sweep, [member(Footprint, 0.0)], F0, Travel0, By0, Travel, By, Members, Force),
    reverse(Members, [_|Met]),
    maplist([member(fp(B, _, _, _), _), B]>>true, Met, Chain).

%  grow_chain(+Sweep, +Members, +Force, +Bound, +BoundBy, -Travel, -By, -All, -Total): Members
%  (newest first) pushed together have come to Bound at the latest, stopped by BoundBy.
grow_chain(Sweep, Members, Force, Bound, BoundBy, Travel, By, All, Total) :-
    Sweep = sweep(Scene, _, Unit, Max),
    (   next_member(Sweep, Members, Bound, Distance, Footprint)
    ->  Footprint = fp(Other, _, _, _),
        friction_force(Scene, Other, F),
        Force1 is Force + F,
        (   Force1 > Max
        ->  Travel = Distance, By = body(Other), All = Members, Total = Force
        ;   travel_obstacles(Scene, Index),
            scene_workspace(Scene, Workspace),
            unit_travel(Footprint, Unit, Index, Workspace, Own, OwnBy),
            (   Distance + Own < Bound
            ->  Bound1 is Distance + Own, By1 = OwnBy
            ;   Bound1 = Bound, By1 = BoundBy
            ),
            grow_chain(Sweep, [member(Footprint, Distance)|Members], Force1, Bound1, By1,
                       Travel, By, All, Total)
        )
    ;   Travel = Bound, By = BoundBy, All = Members, Total = Force
    ).

%  next_member(+Sweep, +Members, +Bound, -Distance, -Footprint): the first movable body, not one
%  of Members, that a member meets before the chain has travelled Bound, and the chain's travel
%  then (a member that joined at S and has moved D meets it at S + D). The chain's travel is
%  searched in stretches, each twice as long as the one before: a body met within a stretch is
%  the first, and the search costs the bodies near the chain, not all of those its sweep to
%  Bound would pass.
next_member(Sweep, Members, Bound, Distance, Footprint) :-
    chain_stretch(Sweep, Members, Bound, 0.0, 0.5, Distance, Footprint).

chain_stretch(Sweep, Members, Bound, From, Stretch, Distance, Footprint) :-
    To is min(Bound, From + Stretch),
    (   member_met(Sweep, Members, From, To, Found)
    ->  Found = Distance-Footprint
    ;   To < Bound,
        Longer is 2 * Stretch,
        chain_stretch(Sweep, Members, Bound, To, Longer, Distance, Footprint)
    ).

%  member_met(+Sweep, +Members, +From, +To, -Found): Distance-Footprint of the first movable body,
%  not a member, that a member meets while the chain travels from From to To (none before From:
%  the stretches before found none); fails when none does.
member_met(sweep(Scene, Footprints, Unit, _), Members, From, To, First) :-
    contact_slop(Slop),
    Unit = [UX, UY],
    findall(D-Other,
            ( member(member(fp(B, _, Corners, BBox), Start), Members),
              Reach is To - Start,
              Reach > 0,
              Begin is max(0.0, From - Start),
              swept_bbox(BBox, Unit, Begin, Reach, Swept),
              near_footprints(Footprints, B, Swept, Near),
              span([UY, -UX], Corners, Side0, Side1),
              span(Unit, Corners, _, Front),
              member(Other, Near),
              Other = fp(O, _, OtherCorners, _),
              in_corridor(OtherCorners, [UY, -UX], Side0, Side1, Unit, Front, Reach, Slop),
              \+ memberchk(member(fp(O, _, _, _), _), Members),
              body_kind(Scene, O, movable),
              first_contact(Corners, Unit, OtherCorners, Slop, Contact),
              D is Start + Contact,
              D >= From,
              D < To ),
            Found),
    Found \== [],
    keysort(Found, [First|_]).

%  span(+Axis, +Corners, -Min, -Max): the projection of the rectangle on Axis.
span([AX, AY], [[X0, Y0], [X1, Y1], [X2, Y2], [X3, Y3]], Min, Max) :-
    P0 is AX*X0 + AY*Y0, P1 is AX*X1 + AY*Y1, P2 is AX*X2 + AY*Y2, P3 is AX*X3 + AY*Y3,
    Min is min(min(P0, P1), min(P2, P3)),
    Max is max(max(P0, P1), max(P2, P3)).

%  in_corridor(+Corners, +Normal, +Side0, +Side1, +Unit, +Front, +Reach, +Slop): the rectangle
%  lies across the corridor the sweep covers (between Side0 and Side1 on its Normal) and not
%  wholly behind the swept body's front nor beyond what it reaches: only such a body can be met
%  (a cheap test before the exact first_contact/5).
in_corridor(Corners, Normal, Side0, Side1, Unit, Front, Reach, Slop) :-
    span(Normal, Corners, Min, Max),
    Max > Side0 + Slop, Min < Side1 - Slop,
    span(Unit, Corners, Near, Far),
    Far > Front - Reach - 1.0e-9,
    Near < Front + Reach + Slop.

%! pose_travels(+Scene, +Footprint, -Travels:list) is det.
%  Travel-StoppedBy of each push direction in order, against what never moves (push_travel/6),
%  for the body of Footprint at its pose there.
pose_travels(Scene, fp(Body, Pose, Corners, BBox), Travels) :-
    scene_loaded(Scene, Generation),
    term_hash(Body-Pose, Hash),
    (   travel_memo_(Hash, Scene, Generation, Body-Pose, Found)
    ->  Travels = Found
    ;   travel_obstacles(Scene, Index),
        scene_workspace(Scene, Workspace),
        findall(Travel-By,
                ( push_direction(D),
                  push_travel(fp(Body, Pose, Corners, BBox), D, Index, Workspace, Travel, By) ),
                Travels),
        travel_memo_spare(Spare),
        remember(ontoplan_travel_memo_size, Spare, Scene, travel_memo_(_, _, _, _, _),
                 travel_memo_(Hash, Scene, Generation, Body-Pose, Travels))
    ).

%! remember(+Counter, +Spare, +Scene, :Forget, :Fact) is det.
%
%  Add Fact, about a body of Scene, to a memo of the process: when the memo holds its limit
%  (memo_limit/3) it is emptied first (every clause of Forget). Counter names the flag that
%  counts the memo's facts (threads update flags atomically).
remember(Counter, Spare, Scene, Forget, Fact) :-
    flag(Counter, Size, Size + 1),
    (   memo_full(Scene, Spare, Size)
    ->  retractall(Forget),
        flag(Counter, _, 1)
    ;   true
    ),
    assertz(Fact).

%  active_directions(+MRegions, -Directions): the directions of the active mRegions, in order.
active_directions([], []).
active_directions([mregion(D, _, Active, _, _)|MRegions], Directions) :-
    (   Active == true
    ->  Directions = [D|Directions1]
    ;   Directions = Directions1
    ),
    active_directions(MRegions, Directions1).
