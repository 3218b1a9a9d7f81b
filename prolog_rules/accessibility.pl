:- module(accessibility,
    [ set_region_access/2,     % +Scene, +Facts
      nonvalid/4,              % +Scene, ?Region, -Reason, -Detail
      nonvalid_propositions/2  % +Scene, -Nonvalid
    ]).
/** <module> Accessibility of the propositional regions: the paper's F(K, Pi) -> M_p

A proposition is nonvalid when the robot cannot reach its region. The geometry (shapely, in
kb/geometry.py) is computed outside Prolog and handed in as one fact per region, for the scene's
initial state; these rules decide from the facts and the classification whether and why a
region is inaccessible. Movable bodies that the robot can push never make a region
inaccessible: they are pushed away.

A fact is `access(Region, Inside, PointFixed, PointAll, DiscFixed, DiscAll)`, each flag `true`
or `false`:
  - Inside: the region has area inside the workspace;
  - PointFixed: a point reaches it from the robot's start through the workspace minus the fixed
    bodies; PointAll: also avoiding the bodies the robot cannot move (immovable, jammed);
  - DiscFixed, DiscAll: the same for a disc of the robot's radius.

Reasons, in order of precedence: `'outside-workspace'`, `enclosed` (fixed bodies alone close it
off), `'blocked-by-immovable'` (the way is closed, or too narrow for the robot, only because of
bodies the robot cannot move: immovable or jammed ones), `'too-narrow'` (the robot does not fit
through the fixed bodies' gaps).
*/

:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(scene_kb).
:- use_module(classification).

:- dynamic region_access_/7.

%! set_region_access(+Scene, +Facts:list) is det.
%
%  Replace the scene's accessibility facts by Facts (a list of access/6 terms, see the module
%  header). Throws ontoplan(bad_access(Region)) for a region the scene does not have.
set_region_access(Scene, Facts) :-
    forall(member(access(R, _, _, _, _, _), Facts),
           ( region(Scene, R) -> true ; throw(ontoplan(bad_access(R))) )),
    retractall(region_access_(Scene, _, _, _, _, _, _)),
    forall(member(access(R, I, PF, PA, DF, DA), Facts),
           assertz(region_access_(Scene, R, I, PF, PA, DF, DA))).

%! nonvalid(+Scene, ?Region, -Reason, -Detail:string) is nondet.
%
%  Region is not accessible to the robot, for Reason (the first that applies), explained by
%  Detail. A region without facts counts as accessible: Python sets them for every region on load.
nonvalid(Scene, Region, Reason, Detail) :-
    (   nonvar(Region)
    ->  once(region_access_(Scene, Region, Inside, PointFixed, PointAll, DiscFixed, DiscAll))
    ;   region_access_(Scene, Region, Inside, PointFixed, PointAll, DiscFixed, DiscAll)
    ),
    reason(Inside, PointFixed, PointAll, DiscFixed, DiscAll, Reason),
    detail(Reason, Scene, Region, Detail).

reason(false, _, _, _, _, 'outside-workspace') :- !.
reason(_, false, _, _, _, enclosed) :- !.
reason(_, _, false, _, _, 'blocked-by-immovable') :- !.
reason(_, _, _, true, false, 'blocked-by-immovable') :- !.
reason(_, _, _, _, false, 'too-narrow').

%! nonvalid_propositions(+Scene, -Nonvalid:list) is det.
%  M_p: every nonvalid region as nonvalid(Region, Reason, Detail), in the scene's region order.
nonvalid_propositions(Scene, Nonvalid) :-
    findall(nonvalid(R, Reason, Detail),
            ( region(Scene, R), nonvalid(Scene, R, Reason, Detail) ),
            Nonvalid).

detail('outside-workspace', _, Region, Detail) :-
    format(string(Detail), "region ~w lies outside the workspace", [Region]).
detail(enclosed, _, Region, Detail) :-
    format(string(Detail), "fixed bodies close region ~w off from the robot's start", [Region]).
detail('blocked-by-immovable', Scene, Region, Detail) :-
    findall(B, body_kind(Scene, B, immovable), Heavy),
    findall(B, body_kind(Scene, B, jammed), Jammed),
    robot_max_force(Scene, Max),
    findall(Part, ( Heavy \== [], atomic_list_concat(Heavy, ', ', Names),
                    format(string(Part), "too heavy to push with ~w N: ~w", [Max, Names])
                  ; Jammed \== [], atomic_list_concat(Jammed, ', ', Names),
                    format(string(Part), "jammed, no push can move them: ~w", [Names]) ),
            Parts),
    atomic_list_concat(Parts, '; ', Why),
    format(string(Detail), "the way to region ~w is closed by bodies the robot cannot move (~w)",
           [Region, Why]).
detail('too-narrow', Scene, Region, Detail) :-
    robot_radius(Scene, R),
    Width is 2 * R,
    format(string(Detail), "every way to region ~w is narrower than the robot (~w m)",
           [Region, Width]).
