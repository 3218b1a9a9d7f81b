:- begin_tests(accessibility, [setup(load_fixture(regions, ac)), cleanup(unload_scene(ac))]).

%  access(Region, Inside, PointFixed, PointAll, DiscFixed, DiscAll)
facts([ access(p1, true, true, true, true, true),
        access(p2, false, false, false, false, false),
        access(p3, true, false, false, false, false),
        access(p4, true, true, false, false, false),
        access(p5, true, true, true, false, false) ]).

with_facts :- facts(Facts), set_region_access(ac, Facts).

test(reasons, [setup(with_facts),
               true(Found == [p2-'outside-workspace', p3-enclosed, p4-'blocked-by-immovable',
                              p5-'too-narrow'])]) :-
    nonvalid_propositions(ac, Nonvalid),
    findall(P-R, member(nonvalid(P, R, _), Nonvalid), Found).

test(accessible_region_is_valid, [setup(with_facts)]) :-
    \+ nonvalid(ac, p1, _, _).

test(narrow_only_because_of_immovable_bodies) :-
    set_region_access(ac, [access(p1, true, true, true, true, false)]),
    nonvalid(ac, p1, 'blocked-by-immovable', _).

test(point_reach_alone_is_not_enough) :-
    set_region_access(ac, [access(p1, true, true, true, false, false)]),
    nonvalid(ac, p1, 'too-narrow', Detail),
    once(sub_string(Detail, _, _, _, "0.5 m")).

test(detail_names_the_heavy_bodies, [setup(with_facts)]) :-
    nonvalid(ac, p4, _, Detail),
    once(sub_string(Detail, _, _, _, "crate")).

test(facts_are_replaced) :-
    with_facts,
    set_region_access(ac, [access(p3, true, true, true, true, true)]),
    nonvalid_propositions(ac, []).

test(region_without_facts_is_accessible) :-
    set_region_access(ac, []),
    \+ nonvalid(ac, _, _, _).

test(unknown_region_refused, [throws(ontoplan(bad_access(nowhere)))]) :-
    set_region_access(ac, [access(nowhere, true, true, true, true, true)]).

:- end_tests(accessibility).
