:- begin_tests(answers, [setup(load_fixture(classes, an)), cleanup(unload_scene(an))]).

:- use_module(library(http/json)).

%  read_json(+Text, -Json): Text read back by SWI-Prolog's own JSON reader, strings as strings,
%  so that the answers are checked by a reader that is not the one they were written for.
read_json(Text, Json) :-
    open_string(Text, In),
    json_read(In, Json, [value_string_as(string), null(null), true(true), false(false)]).

test(inference_answer_is_the_kappa_as_json) :-
    initial_state(an, State),
    inference(an, State, none, kappa(Bodies, none)),
    inference_answer(an, State, none, Text),
    read_json(Text, [BodiesJson, null]),
    length(Bodies, N), length(BodiesJson, N),
    Bodies = [body(Name, Class, false, Directions, [mregion(D, Reason, By, Corners)|_])|_],
    BodiesJson = [[NameS, ClassS, false, DirectionsS, [DS, ReasonJ, ByJ|Corners1]|_]|_],
    atom_string(Name, NameS), atom_string(Class, ClassS), atom_string(D, DS),
    maplist(atom_string, Directions, DirectionsS),
    ( Reason == none -> ReasonJ == null ; atom_string(Reason, ReasonJ) ),
    ( By == none -> ByJ == null ; atom_string(By, ByJ) ),
    Corners1 == Corners.                         % the same floats, to the last bit

test(occupied_mregion_names_its_occupant) :-
    initial_state(an, State),
    inference_answer(an, State, none, Text),
    read_json(Text, [Bodies, _]),
    member(["wall-box", _, _, _|MRegions], Bodies),
    memberchk(["+x", "occupied", "wall"|_], MRegions).

test(changes_as_json, [true(Changes == [["wall-box", "ConstraintOrientedMovableBody",
                                          "FreelyMovableBody", ["+x"], []]])]) :-
    initial_state(an, Before),
    inference_answer(an, state(robot(2.9, 2.0, 0.0), [pose('wall-box', 3.0, 2.0, 0.0)]), Before,
                     Text),
    read_json(Text, [_, Changes]).

test(evaluate_answer_gives_psi_and_json) :-
    evaluate_answer(an, none, Psi, Text),
    read_json(Text, [Nonvalid, Bodies]),
    Psi == none,
    is_list(Nonvalid),
    length(Bodies, 6).

test(json_text_of_a_json_shaped_term, [true(Text == "[\"a\",1,-2.5,true,null,[]]")]) :-
    json_text(["a", 1, -2.5, true, null, []], Text).

:- end_tests(answers).
