:- module(answers,
    [ inference_answer/4,      % +Scene, +State, +Previous, -Text
      evaluate_answer/4,       % +Scene, +Formula, -Psi, -Text
      json_text/2              % +Json, -Text
    ]).
/** <module> The rule base's answers to the Python side, as one JSON text each

The answers of inference and evaluate hold a few hundred atoms and floats. Read back term by
term through the foreign interface they cost about four foreign calls each, more than the rules
take to find them; written here as one JSON text (writeq of a JSON-shaped term: lists, numbers,
strings and the atoms true, false and null) they cross the bridge in one call and are parsed by
Python's C JSON reader. The shapes are arrays, mapped to the JSON of ARCHITECTURE.md
("Knowledge answers") by kb/local.py:

  - body: `[Name, Class, Immovable, PushDirections, MRegion...]`, Immovable a boolean, its
    mRegions (none for a fixed body) the rest of the row;
  - mRegion: `[Direction, Reason, By, X0, Y0, X1, Y1, X2, Y2, X3, Y3]`, Reason and By null when
    the mRegion is active and nothing occupies it, the corners as in inference:kappa/3;
  - change: `[Body, FromClass, ToClass, Activated, Deactivated]`.

Flat rows, because the writer's cost is per list cell (about as much for `[` and `]` as for a
number): nested corner pairs made a fifth of the text's cells.

writeq writes a string as JSON only while it holds no control characters: these answers are
made of numbers, the rules' own words and the scene's names, which kb/scene.py restricts to
`[a-z0-9-]`. Validity answers quote the body names a client sent, any text, and keep to the
term path (they are small). The term answers (inference:inference/4, evaluate/3) stay what
users of `/v1/query` and the plunit suites see; this module only changes how they travel.
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(apply)).
:- use_module(inference).

%! inference_answer(+Scene, +State, +Previous, -Text:string) is det.
%  inference/4 as the JSON text `[Bodies, Changes]`, Changes null without a Previous state.
inference_answer(Scene, State, Previous, Text) :-
    inference(Scene, State, Previous, kappa(Bodies, Changes)),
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

%! json_text(+Json, -Text:string) is det.
%
%  Text is the JSON of the JSON-shaped term Json (lists, finite numbers, strings and the atoms
%  true, false and null): writeq writes such a term as JSON. (kb/local.py refuses a text that
%  is not JSON, naming the predicate, so a term of another shape is a clear error, not a wrong
%  answer.)
json_text(Json, Text) :-
    term_string(Json, Text).     % quoted, as writeq; half the time of format/3's ~q

body_json(body(Name, Class, Immovable, Directions, MRegions),
          [NameS, ClassS, Immovable, DirectionsS|MRegionsJson]) :-
    atom_string(Name, NameS),
    atom_string(Class, ClassS),
    maplist(atom_string, Directions, DirectionsS),
    maplist(mregion_json, MRegions, MRegionsJson).

mregion_json(mregion(Direction, Reason, By, Corners), [DirectionS, ReasonJ, ByJ|Corners]) :-
    atom_string(Direction, DirectionS),
    name_or_null(Reason, ReasonJ),
    name_or_null(By, ByJ).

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

string_text(Text, String) :- string(Text), !, String = Text.
string_text(Text, String) :- format(string(String), "~w", [Text]).
