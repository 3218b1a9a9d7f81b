:- module(inference,
    [ kappa/3,                 % +Scene, +State, -Bodies
      movable_kappa/3,         % +Scene, +State, -Bodies
      static_kappa/2,          % +Scene, -Bodies
      inference/4,             % +Scene, +State, +Previous, -Kappa
      inference/5,             % +Scene, +State, +Previous, +Focus, -Kappa
      validity/4,              % +Scene, +State, +Contacts, -Validity
      validities/3,            % +Scene, +Checks, -Validities
      evaluate/3,              % +Scene, +Formula, -Evaluation
      initial_state/2          % +Scene, -State
    ]).
/** <module> INFERENCE, the knowledge part of VALIDITYCHECKER, and Evaluate (Algorithm 2)

The instantiated knowledge kappa of a state is, for every body in the scene's order,
`body(Name, Class, Kind, PushDirections, MRegions)` (Kind as classification:body_kind/3), each
mRegion as `mregion(Direction, Reason, By, [X0, Y0, X1, Y1, X2, Y2, X3, Y3], Push, Contact)`
(Reason `none` when it is active; the corners counter-clockwise) with the effect of its push,
`push(Travel, StoppedBy, Useful, Chain, Force)` (classification:chain_push/6: the bodies the
push carries along and their friction with the pushed body's), and Contact `true` when the
robot may touch the body from it (contact.pl). Only the bodies this robot can push depend
on the state: fixed, immovable and jammed bodies are op:FixedBody without mRegions in every
state.
INFERENCE: E_{i+1} x kappa_i -> kappa_{i+1} is the knowledge of the pushable bodies in the new
state, together with how it changed against the previous state:
`change(Body, FromClass, ToClass, Activated, Deactivated)` for every body whose class or push
directions differ.

States are `state(robot(X, Y, Yaw), Poses)`, Poses a list of `pose(Body, X, Y, Yaw)`; bodies
without a pose stand at their scene pose.

INFERENCE is incremental: a planner's states differ from one another by the few bodies its robot
pushed, and a body's knowledge depends on its pose and on the bodies around it, those of its
mRegions and those its pushes' chains meet, which the rules look up through
mregions:near_footprints/4 alone. So the knowledge of a body is kept with the record of those
lookups (knowledge_memo_/6), and asked again in a state where each lookup finds the same bodies
at the same poses it is that knowledge again: only the bodies that moved, and those whose
neighbourhood a moved body entered or left, are worked out anew. The memo is the process's, two
neighbourhoods per body and pose, bounded (classification:remember/5) by the scene's movable
bodies twice over and 1024 bodies more: about 2.8 KB a body, a few megabytes at most.
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(ordsets)).
:- use_module(scene_kb).
:- use_module(classification).
:- use_module(mregions).
:- use_module(rectangles).
:- use_module(accessibility).
:- use_module(contact).
:- use_module(ltl).

%  knowledge_memo_(Hash, Scene, Generation, Body-Pose, Record, Knowledge): the kappa of Body at
%  Pose in a state whose neighbourhoods are those of Record (mregions:recorded_neighbourhoods/3).
:- dynamic knowledge_memo_/6.

%! kappa(+Scene, +State, -Bodies:list) is det.
%  The instantiated knowledge of every body in State.
kappa(Scene, State, Bodies) :-
    bodies_knowledge(Scene, State, _, Bodies).

%! movable_kappa(+Scene, +State, -Bodies:list) is det.
%  The instantiated knowledge of the bodies this robot can push, in State.
movable_kappa(Scene, State, Bodies) :-
    bodies_knowledge(Scene, State, movable, Bodies).

%  focused_kappa(+Scene, +State, +Focus, -Bodies): movable_kappa/3 of the bodies named in Focus
%  only (`all`: of all), in the scene's order.
focused_kappa(Scene, State, all, Bodies) :- !,
    movable_kappa(Scene, State, Bodies).
focused_kappa(Scene, State, Focus, Bodies) :-
    sort(Focus, Named),
    state_view(Scene, State, View),
    findall(B, ( body_kind(Scene, B, movable), ord_memberchk(B, Named) ), Selected),
    maplist(body_knowledge(Scene, View), Selected, Bodies).

%! static_kappa(+Scene, -Bodies:list) is det.
%  The instantiated knowledge of the fixed, immovable and jammed bodies, the same in every state.
static_kappa(Scene, Bodies) :-
    findall(B, ( body_kind(Scene, B, Kind), Kind \== movable ), Static),
    maplist(body_knowledge(Scene, []), Static, Bodies).   % classify/5 needs no footprints for them

%  bodies_knowledge(+Scene, +State, ?Kind, -Bodies): kappa of the bodies of Kind (any if unbound).
bodies_knowledge(Scene, State, Kind, Bodies) :-
    state_view(Scene, State, View),
    findall(B, body_kind(Scene, B, Kind), Selected),
    maplist(body_knowledge(Scene, View), Selected, Bodies).

%  body_knowledge(+Scene, +Footprints, +Body, -Knowledge): kappa of Body in the state of
%  Footprints; of a pushable body from the knowledge memo where it holds (knowledge_memo_/6).
body_knowledge(Scene, Footprints, B, Knowledge) :-
    Footprints \== [],
    body_kind(Scene, B, movable), !,
    body_footprint(Footprints, B, fp(_, Pose, _, _)),
    scene_loaded(Scene, Generation),
    term_hash(B-Pose, Hash),
    (   knowledge_memo_(Hash, Scene, Generation, B-Pose, Record, Found),
        same_neighbourhoods(Footprints, Record)
    ->  Knowledge = Found
    ;   recorded_neighbourhoods(Footprints, found_knowledge(Scene, Footprints, B, Knowledge), Record),
        forget_older(Hash, Scene, Generation, B-Pose),
        knowledge_memo_spare(Spare),
        remember(ontoplan_knowledge_memo_size, Spare, Scene, knowledge_memo_(_, _, _, _, _, _),
                 knowledge_memo_(Hash, Scene, Generation, B-Pose, Record, Knowledge))
    ).
body_knowledge(Scene, Footprints, B, Knowledge) :-
    found_knowledge(Scene, Footprints, B, Knowledge).

%  forget_older(+Hash, +Scene, +Generation, +Key): before a memo of Key is added, forget all but
%  its newest knowledge_memo_per_pose/1 - 1: every memo of a key is checked in turn when the key
%  is asked for, and a body standing still while others move about it would gather one for every
%  neighbourhood it had.
forget_older(Hash, Scene, Generation, Key) :-
    knowledge_memo_per_pose(Most),
    findall(Ref, clause(knowledge_memo_(Hash, Scene, Generation, Key, _, _), true, Ref), Refs),
    length(Refs, N),
    (   N >= Most
    ->  Drop is N - Most + 1,
        length(Older, Drop),
        append(Older, _, Refs),
        maplist(erase_memo, Older)
    ;   true
    ).

erase_memo(Ref) :-
    ignore(catch(erase(Ref), error(existence_error(_, _), _), true)).   % another thread was first

%  knowledge_memo_per_pose(-Most): how many neighbourhoods of one body at one pose are kept.
knowledge_memo_per_pose(2).

%  knowledge_memo_spare(-Bodies): the knowledge memo's room beyond twice the movable bodies
%  (classification:memo_limit/3), in bodies: about 2.8 KB each.
knowledge_memo_spare(1024).

%  found_knowledge(+Scene, +Footprints, +Body, -Knowledge): kappa of Body derived by the rules.
found_knowledge(Scene, Footprints, B, body(B, Class, Kind, Directions, MRegions)) :-
    classify(Scene, Footprints, B, Class, knowledge(Kind, Directions, Found, Pushes)),
    (   Found == []
    ->  Faces = []
    ;   body_footprint(Footprints, B, Footprint),
        contact_faces(Scene, Footprint, Faces)
    ),
    maplist(answer_mregion(Faces), Found, Pushes, MRegions).

answer_mregion(Faces, mregion(D, [[X0, Y0], [X1, Y1], [X2, Y2], [X3, Y3]], _, Reason, By), Push,
               mregion(D, Reason, By, [X0, Y0, X1, Y1, X2, Y2, X3, Y3], Push, Contact)) :-
    ( memberchk(D, Faces) -> Contact = true ; Contact = false ).

%! inference(+Scene, +State, +Previous, -Kappa) is det.
%
%  Kappa = kappa(Bodies, Changes): the knowledge of the pushable bodies in State
%  (movable_kappa/3) and its changes since the state Previous (Changes is `none` when Previous
%  is `none`).
inference(Scene, State, Previous, Kappa) :-
    inference(Scene, State, Previous, all, Kappa).

%! inference(+Scene, +State, +Previous, +Focus, -Kappa) is det.
%  inference/4 for the bodies named in the list Focus only (`all`: every pushable body): a
%  planner asks about the bodies near its robot, not about hundreds metres away.
inference(Scene, State, Previous, Focus, kappa(Bodies, Changes)) :-
    focused_kappa(Scene, State, Focus, Bodies),
    (   Previous == none
    ->  Changes = none
    ;   focused_kappa(Scene, Previous, Focus, Before),
        changes(Before, Bodies, Changes)
    ).

changes(Before, After, Changes) :-
    foldl(change, Before, After, Found, []),
    Changes = Found.

change(body(B, From, _, Old, _), body(B, To, _, New, _), Changes, Rest) :-
    (   From == To, Old == New
    ->  Changes = Rest
    ;   subtract(New, Old, Activated),
        subtract(Old, New, Deactivated),
        Changes = [change(B, From, To, Activated, Deactivated)|Rest]
    ).

%! validity(+Scene, +State, +Contacts:list, -Validity) is det.
%
%  Whether the robot's contacts with the bodies named in Contacts are allowed in State:
%  Validity = validity(Valid, Violations), Valid `true` when Violations is empty. A violation is
%  `violation(Body, Reason, Detail)` with Reason `'unknown-body'`, `'fixed-body'` (also an
%  immovable or jammed body) or `'not-in-active-mregion'` (the robot is beside none of the body's
%  contact faces or corners, contact.pl), or `violation(none, 'outside-workspace', Detail)` when
%  the robot's reference point has left the workspace. Only the touched bodies' poses matter.
validity(Scene, State, Contacts, validity(Valid, Violations)) :-
    State = state(robot(X, Y, _), _),
    sort(Contacts, Bodies),
    state_view(Scene, State, View),
    convlist(contact_violation(Scene, View, X, Y), Bodies, ContactViolations),
    (   inside_workspace(Scene, X, Y)
    ->  Violations = ContactViolations
    ;   format(string(D), "the robot's reference point (~4f, ~4f) is outside the workspace", [X, Y]),
        append(ContactViolations, [violation(none, 'outside-workspace', D)], Violations)
    ),
    ( Violations == [] -> Valid = true ; Valid = false ).

%! validities(+Scene, +Checks:list, -Validities:list) is det.
%
%  validity/4 for each `check(State, Contacts)` of Checks, in order: the contact checks of one
%  propagation in one query (a planner asks for all steps of a control at once, and over HTTP
%  one round trip serves them all).
validities(Scene, Checks, Validities) :-
    maplist(check_validity(Scene), Checks, Validities).

check_validity(Scene, check(State, Contacts), Validity) :-
    validity(Scene, State, Contacts, Validity).

contact_violation(Scene, _, _, _, Body, violation(Body, 'unknown-body', D)) :-
    \+ body(Scene, Body, _), !,
    format(string(D), "the scene has no body named ~q", [Body]).
contact_violation(Scene, View, X, Y, Body, Violation) :-
    body_kind(Scene, Body, Kind),
    (   Kind \== movable
    ->  fixed_detail(Kind, Scene, Body, D),
        Violation = violation(Body, 'fixed-body', D)
    ;   body_footprint(View, Body, Footprint),
        contact_faces(Scene, Footprint, Faces),
        \+ contact_allowed(Scene, Footprint, Faces, X, Y)
    ->  atomic_list_concat(Faces, ', ', Allowed),
        format(string(D), "the robot at (~4f, ~4f) is beside no face of ~w it may be touched from (faces of the pushes: ~w)",
               [X, Y, Body, Allowed]),
        Violation = violation(Body, 'not-in-active-mregion', D)
    ).

fixed_detail(fixed, _, Body, D) :-
    format(string(D), "~w is a fixed body", [Body]).
fixed_detail(immovable, Scene, Body, D) :-
    friction_force(Scene, Body, F),
    robot_max_force(Scene, Max),
    format(string(D), "~w is immovable for this robot: its friction force ~2f N exceeds ~w N",
           [Body, F, Max]).
fixed_detail(jammed, _, Body, D) :-
    format(string(D), "~w is jammed: no push can move it", [Body]).

%! initial_state(+Scene, -State) is det.
%  E_init: the robot at its start, every body at its scene pose.
initial_state(Scene, state(robot(X, Y, Yaw), [])) :-
    robot_start(Scene, X, Y, Yaw).

%! evaluate(+Scene, +Formula, -Evaluation) is det.
%
%  Algorithm 2 on Formula (an LTL term in negation normal form, or `none`):
%  Evaluation = evaluation(Psi, Nonvalid, Bodies) with Psi the simplified formula or `null` when
%  it is infeasible (`none` without a formula), Nonvalid the scene's nonvalid propositions
%  (accessibility:nonvalid_propositions/2) and Bodies the knowledge of E_init (kappa/3).
evaluate(Scene, Formula, evaluation(Psi, Nonvalid, Bodies)) :-
    nonvalid_propositions(Scene, Nonvalid),
    (   Formula == none
    ->  Psi = none
    ;   findall(P, member(nonvalid(P, _, _), Nonvalid), Props),
        simplify(Formula, Props, Psi)
    ),
    initial_state(Scene, State),
    kappa(Scene, State, Bodies).
