:- begin_tests(answers, [setup(load_fixture(classes, an)), cleanup(unload_scene(an))]).

:- use_module(library(http/json)).

%  read_json(+Text, -Json): Text read back by SWI-Prolog's own JSON reader, strings as strings,
%  so that the answers are checked by a reader that is not the one they were written for.
read_json(Text, Json) :-
    open_string(Text, In),
    json_read(In, Json, [value_string_as(string), null(null), true(true), false(false)]).

%  string_or_null(?Term, ?Json): an atom and its JSON string, `none` (`workspace_edge`) as null.
string_or_null(none, null) :- !.
string_or_null(workspace_edge, null) :- !.
string_or_null(body(Name), S) :- !, atom_string(Name, S).
string_or_null(Atom, S) :- atom_string(Atom, S).

%  Every cell of a body's row is the term's, in the order row_fields/3 gives.
body_row(body(Name, Class, Kind, Directions, MRegions), Row) :-
    row_fields(body, [name, class, kind, push_directions], mregion_rows),
    maplist(string_or_null, [Name, Class, Kind], [NameS, ClassS, KindS]),
    maplist(atom_string, Directions, DirectionsS),
    Row = [NameS, ClassS, KindS, DirectionsS|MRegionRows],
    maplist(mregion_row, MRegions, MRegionRows).

mregion_row(mregion(D, Reason, By, Corners, push(Travel, StoppedBy, Useful, Chain, Force), Contact), Row) :-
    row_fields(mregion, [direction, reason, by, travel, stopped_by, useful, chain, force, contact], corners),
    maplist(string_or_null, [D, Reason, By, StoppedBy], [DS, ReasonJ, ByJ, StoppedByJ]),
    maplist(atom_string, Chain, ChainS),
    Row = [DS, ReasonJ, ByJ, Travel1, StoppedByJ, Useful, ChainS, Force1, Contact|Corners1],
    Travel1 =:= Travel,
    Force1 =:= Force,
    Corners1 == Corners.                          % the same floats, to the last bit

test(inference_answer_is_the_kappa_row_by_row) :-
    initial_state(an, State),
    inference(an, State, none, kappa(Bodies, none)),
    inference_answer(an, State, none, Text),
    read_json(Text, [Rows, null]),
    maplist(body_row, Bodies, Rows).

test(occupied_mregion_names_its_occupant) :-
    initial_state(an, State),
    inference_answer(an, State, none, Text),
    read_json(Text, [Bodies, _]),
    member(["wall-box", _, "movable", _|MRegions], Bodies),
    memberchk(["+x", "occupied", "wall"|_], MRegions).

test(changes_as_json, [true(Changes == [["wall-box", "ConstraintOrientedMovableBody",
                                          "FreelyMovableBody", ["+x"], []]])]) :-
    initial_state(an, Before),
    inference_answer(an, state(robot(2.9, 2.0, 0.0), [pose('wall-box', 3.0, 2.0, 0.0)]), Before,
                     Text),
    read_json(Text, [_, Changes]).

test(evaluate_answer_gives_psi_and_json) :-
    evaluate_answer(an, none, Psi, Text),
    read_json(Text, [Nonvalid, Rows]),
    Psi == none,
    nonvalid_propositions(an, Expected),
    row_fields(nonvalid, [proposition, reason, detail], none),
    maplist([nonvalid(P, R, D), [PS, RS, DS]]>>( atom_string(P, PS), atom_string(R, RS),
                                                 string(DS), D == DS ),
            Expected, Nonvalid),
    initial_state(an, State),
    kappa(an, State, Bodies),
    maplist(body_row, Bodies, Rows).

test(static_answer_is_the_static_kappa_row_by_row) :-
    static_kappa(an, Bodies),
    Bodies = [_|_],
    static_answer(an, Text),
    read_json(Text, Rows),
    maplist(body_row, Bodies, Rows).

test(json_text_of_a_json_shaped_term, [true(Text == "[\"a\",1,-2.5,true,null,[]]")]) :-
    json_text(["a", 1, -2.5, true, null, []], Text).

%  writeq wrote a newline in a string raw and a quote doubled: not JSON (issue 19)
test(json_text_escapes_control_characters_and_quotes,
     [forall(member(S, ["box-1\n", "a\"b", "x\u0001y\tz", "", "\\", "n\u0000"]))]) :-
    json_text([S, 1], Text),
    string_codes(Text, Codes),
    \+ ( member(C, Codes), C < 32 ),
    read_json(Text, [Back, 1]),
    Back == S.

test(constants_are_the_rules_own, [true(Found == [contact_slop-Slop, contact_wedge-Wedge, mregion_depth_radii-Radii])]) :-
    findall(Name-Value, constant(Name, Value), Found),
    rectangles:contact_slop(Slop), contact:contact_wedge(Wedge), mregions:mregion_depth_radii(Radii),
    Wedge =:= 2 * Slop.

:- end_tests(answers).
