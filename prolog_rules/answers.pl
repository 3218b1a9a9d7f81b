:- module(answers,
    [ inference_answer/4,      % +Scene, +State, +Previous, -Text
      inference_answer/5,      % +Scene, +State, +Previous, +Focus, -Text
      evaluate_answer/4,       % +Scene, +Formula, -Psi, -Text
      static_answer/2,         % +Scene, -Text
      row_fields/3,            % ?Row, -Fields, -Rest
      constant/2,              % ?Name, -Value
      json_text/2              % +Json, -Text
    ]).
/** <module> The rule base's answers to the Python side, as one JSON text each

The answers of inference and evaluate hold a few hundred atoms and floats. Read back term by
term through the foreign interface they cost more than the rules take to find them; written here
as one JSON text (writeq of a JSON-shaped term: lists, numbers, strings and the atoms true, false
and null) they cross the bridge in one call and are parsed by Python's C JSON reader.

Each answer is made of flat rows (arrays), because the writer's cost is per list cell: nested
corner pairs made a fifth of the text's cells. row_fields/3 is the one definition of every row's
fields, which kb/local.py reads to map the rows to the JSON of ARCHITECTURE.md ("Knowledge
answers"): a body's row is followed by its mRegions' rows, an mRegion's by its corners.

writeq writes a string as JSON only while it holds no control character and no double quote:
these answers are made of numbers, the rules' own words and the scene's names, which kb/scene.py
restricts to `[a-z0-9-]`, and json_text/2 writes any other text with json_write/3. Validity
answers keep to the term path (they are small). The term answers (inference:inference/4, evaluate/3) stay what
users of `/v1/query` and the plunit suites see; this module only changes how they travel.
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(http/json), [json_write/3]).
:- use_module(inference).
:- use_module(rectangles, [contact_slop/1]).
:- use_module(contact, [contact_wedge/1]).
:- use_module(mregions, [mregion_depth_radii/1]).

%! constant(?Name, -Value) is nondet.
%  The constants of the rules that the planner's own geometry takes from them (kb/planar.py):
%  the contact slop (m), the least room beside a face the robot gets at (m), and how deep an
%  mRegion is in robot radii. Read by KnowledgeBase.constants, in-process or over HTTP.
constant(contact_slop, Slop) :- contact_slop(Slop).
constant(contact_wedge, Gap) :- contact_wedge(Gap).
constant(mregion_depth_radii, Radii) :- mregion_depth_radii(Radii).

%! inference_answer(+Scene, +State, +Previous, -Text:string) is det.
%  inference/4 as the JSON text `[Bodies, Changes]`, Changes null without a Previous state.
inference_answer(Scene, State, Previous, Text) :-
    inference_answer(Scene, State, Previous, all, Text).

%! inference_answer(+Scene, +State, +Previous, +Focus, -Text:string) is det.
%  inference/5 (the bodies of Focus only, or `all`) as inference_answer/4 writes it.
inference_answer(Scene, State, Previous, Focus, Text) :-
    inference(Scene, State, Previous, Focus, kappa(Bodies, Changes)),
    maplist(body_json, Bodies, BodiesJson),
    (   Changes == none
    ->  ChangesJson = null
    ;   maplist(change_json, Changes, ChangesJson)
    ),
    json_text([BodiesJson, ChangesJson], Text).

%! evaluate_answer(+Scene, +Formula, -Psi, -Text:string) is det.
%  evaluate/3: Psi as the term it gives (an LTL term, `null` or `none`), the nonvalid
%  propositions and the bodies' knowledge as the JSON text `[Nonvalid, Bodies]`, a nonvalid
%  proposition `[Proposition, Reason, Detail]`.
evaluate_answer(Scene, Formula, Psi, Text) :-
    evaluate(Scene, Formula, evaluation(Psi, Nonvalid, Bodies)),
    maplist(nonvalid_json, Nonvalid, NonvalidJson),
    maplist(body_json, Bodies, BodiesJson),
    json_text([NonvalidJson, BodiesJson], Text).

%! static_answer(+Scene, -Text:string) is det.
%  inference:static_kappa/2 as the JSON text of its body rows (what a scene's load keeps: read
%  term by term, the rows of a scene of 10^4 bodies took longer to cross than to find).
static_answer(Scene, Text) :-
    static_kappa(Scene, Bodies),
    maplist(body_json, Bodies, BodiesJson),
    json_text(BodiesJson, Text).

%! row_fields(?Row, -Fields:list, -Rest) is nondet.
%
%  The rows of the answers: Fields names the row's leading cells in order, Rest what the rest of
%  the row holds.
row_fields(body, [name, class, kind, push_directions], mregion_rows).
row_fields(mregion, [direction, reason, by, travel, stopped_by, useful, chain, force, contact], corners).
row_fields(change, [body, from, to, activated, deactivated], none).
row_fields(nonvalid, [proposition, reason, detail], none).

%! json_text(+Json, -Text:string) is det.
%
%  Text is the JSON of the JSON-shaped term Json (lists, finite numbers, strings and the atoms
%  true, false and null). writeq writes such a term as JSON as long as no string holds a
%  control character (written raw, which JSON forbids) or a double quote (written doubled);
%  a text in which either may be is written again by json_write/3, which escapes them: one scan
%  of the text, the slower writer only for such rare answers. (kb/local.py refuses a text that
%  is not JSON, naming the predicate, so a term of another shape is a clear error, not a wrong
%  answer.)
json_text(Json, Text) :-
    term_string(Json, Quoted),     % quoted, as writeq
    (   plain_json(Quoted)
    ->  Text = Quoted
    ;   with_output_to(string(Text), json_write(current_output, Json, [width(0)]))
    ).

%  plain_json(+Text): Text holds no control character and no "" (a quote in a string, or an
%  empty string: either way json_write/3 is right). split_string/4 takes its separators as a C
%  string, which ends at a NUL: that one is looked for on its own.
plain_json(Text) :-
    control_characters(Controls),
    split_string(Text, Controls, "", [_]),
    string_codes(Nul, [0]),
    \+ sub_atom_icasechk(Text, _, Nul),
    \+ sub_atom_icasechk(Text, _, "\"\"").

control_characters(Controls) :-
    numlist(1, 31, Codes),
    string_codes(Controls, Codes).

%  The rows, cell by cell in the order of row_fields/3.
body_json(body(Name, Class, Kind, Directions, MRegions),
          [NameS, ClassS, KindS, DirectionsS|MRegionsJson]) :-
    maplist(atom_string, [Name, Class, Kind], [NameS, ClassS, KindS]),
    maplist(atom_string, Directions, DirectionsS),
    maplist(mregion_json, MRegions, MRegionsJson).

mregion_json(mregion(Direction, Reason, By, Corners, push(Travel, StoppedBy, Useful, Chain, Force), Contact),
             [DirectionS, ReasonJ, ByJ, Travel, StoppedByJ, Useful, ChainS, Force, Contact|Corners]) :-
    atom_string(Direction, DirectionS),
    maplist(atom_string, Chain, ChainS),
    name_or_null(Reason, ReasonJ),
    name_or_null(By, ByJ),
    stopper_json(StoppedBy, StoppedByJ).

change_json(change(Body, From, To, Activated, Deactivated),
            [BodyS, FromS, ToS, ActivatedS, DeactivatedS]) :-
    maplist(atom_string, [Body, From, To], [BodyS, FromS, ToS]),
    maplist(atom_string, Activated, ActivatedS),
    maplist(atom_string, Deactivated, DeactivatedS).

nonvalid_json(nonvalid(Proposition, Reason, Detail), [PropositionS, ReasonS, DetailS]) :-
    atom_string(Proposition, PropositionS),
    atom_string(Reason, ReasonS),
    string_text(Detail, DetailS).

name_or_null(none, null) :- !.
name_or_null(Name, String) :- atom_string(Name, String).

stopper_json(workspace_edge, null).
stopper_json(body(Name), String) :- atom_string(Name, String).

string_text(Text, String) :- string(Text), !, String = Text.
string_text(Text, String) :- format(string(String), "~w", [Text]).
