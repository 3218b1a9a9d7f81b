/** <module> Runs the plunit suites of the rule base

    swipl prolog_rules/run_tests.pl                   every .plt file of this folder
    swipl prolog_rules/run_tests.pl mregions.plt      only the files named

Exits 0 when every test passed, 1 otherwise. Suites load their fixture ontologies
(the .owl files of fixtures/) with load_fixture/2.
*/

:- initialization(main, main).

:- prolog_load_context(directory, Dir),
   asserta(user:rules_directory(Dir)).

:- consult(ontoplan).
:- use_module(library(plunit)).

%! load_fixture(+Name, +Scene) is det.
%  Load fixtures/Name.owl as the scene Scene.
load_fixture(Name, Scene) :-
    rules_directory(Dir),
    format(atom(File), '~w/fixtures/~w.owl', [Dir, Name]),
    read_file_to_string(File, Text, []),
    load_scene(Scene, Text).

main :-
    rules_directory(Dir),
    current_prolog_flag(argv, Named),
    (   Named == []
    ->  directory_files(Dir, Entries),
        include([F]>>file_name_extension(_, plt, F), Entries, Unsorted),
        msort(Unsorted, Files)
    ;   Files = Named
    ),
    forall(member(F, Files),
           ( directory_file_path(Dir, F, Path), load_files(Path, [if(true)]) )),
    (   run_tests
    ->  halt(0)
    ;   halt(1)
    ).
