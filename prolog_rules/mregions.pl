:- module(mregions,
    [ push_direction/1,          % ?Direction
      footprints/3,              % +Scene, +State, -Footprints
      state_view/3,              % +Scene, +State, -View
      indexed_footprints/2,      % +Footprints, -Indexed
      body_footprint/3,          % +Footprints, +Body, -Footprint
      near_footprints/4,         % +Footprints, +Body, +Around, -Near
      recorded_neighbourhoods/3, % +Footprints, :Goal, -Record
      same_neighbourhoods/2,     % +Footprints, +Record
      body_mregions/4,           % +Scene, +Footprints, +Body, -MRegions
      mregions_among/4,          % +Scene, +Footprint, +Near, -MRegions
      face_region/6,             % +Scene, +Footprint, +Near, +Direction, +Depth, -MRegion
      mregion_reach/3,           % +Scene, +Footprint, -Around
      mregion_polygon/6,         % +Pose, +Size, +Radius, +Direction, -Corners, -Face
      mregion_depth/2,           % +Scene, -Depth
      mregion_depth_radii/1,     % -Radii
      inside_workspace/3         % +Scene, +X, +Y
    ]).
/** <module> Manipulation regions (mRegions) of the movable bodies in a state

For a push along direction D of a body's own frame (`'+x'`, `'-x'`, `'+y'`, `'-y'`) the robot
stands beside the opposite face: the mRegion is the rectangle as wide as that face and as deep as
the robot (mregion_depth_radii/1: 2 radius), in world coordinates for the body's pose in the state. It is active when
its axis is allowed for the body, it lies inside the workspace and no other body overlaps it
(rectangles.pl: separating axes of oriented rectangles, after a bounding-box prefilter), both
up to rectangles:contact_slop/1. Touching is not occupying: a box against a wall keeps its
mRegions along the wall, also when the physics has left it a little inside the wall.

States are `state(robot(X, Y, Yaw), Poses)` with Poses a list of `pose(Body, X, Y, Yaw)`; a body
without a pose stands where the scene put it. Polygons are lists of `[X, Y]` corners,
counter-clockwise.

The footprints of a state are asked for in three forms, every predicate here taking each: the
list of all of them (footprints/3), that list indexed (indexed_footprints/2), and a *view*
(state_view/3): the footprints of the scene's own poses, indexed once per load, with those of
the bodies the state moves laid over them. A planner's state moves a few of hundreds of bodies,
and the knowledge of one body asks for its neighbours only: through a view that costs the
neighbourhood, not the scene.
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(apply)).
:- use_module(library(assoc)).
:- use_module(library(lists)).
:- use_module(library(pairs)).
:- use_module(scene_kb).
:- use_module(rectangles).
:- use_module(push_effects).

:- meta_predicate recorded_neighbourhoods(+, 0, -).

%  While recording_ holds (in this thread), near_footprints/4 notes what it is asked for.
:- thread_local recording_/0, recorded_/1.

%! push_direction(?Direction) is nondet.
%  The four push directions in the body frame, in the order answers list them.
push_direction(D) :-
    push_directions(Ds),
    member(D, Ds).

push_directions(['+x', '-x', '+y', '-y']).

direction_axis('+x', x).
direction_axis('-x', x).
direction_axis('+y', y).
direction_axis('-y', y).

%! mregion_depth_radii(-Radii) is det.
%  How deep an mRegion is, in robot radii: as deep as the robot is wide.
mregion_depth_radii(2).

%! mregion_depth(+Scene, -Depth) is det.
%  How deep (metres) the mRegions of Scene's robot are.
mregion_depth(Scene, Depth) :-
    robot_radius(Scene, Radius),
    mregion_depth_radii(Radii),
    Depth is Radii * Radius.

%! footprints(+Scene, +State, -Footprints:list) is det.
%
%  Every body's pose and rectangle in State: `fp(Body, Pose, Corners, bbox(MinX, MinY, MaxX,
%  MaxY))`, in the scene's body order. Fixed bodies stand at their scene pose whatever State
%  says; their rectangles are computed once per load of the scene (layout/2).
footprints(Scene, state(_, Poses), Footprints) :-
    scene_derived(Scene, layout, Layout),
    state_footprints(Layout, Poses, Footprints).

%  layout(+Scene, -Layout): for every body in the scene's order, `fixed(Footprint)` or
%  `loose(Body, Box, ScenePose)`, Box the body's rectangle in its own frame (see footprint/4).
layout(Scene, Layout) :-
    findall(Entry,
            ( body(Scene, Body, Kind),
              body_size(Scene, Body, SX, SY),
              XMin is -SX/2, XMax is SX/2, YMin is -SY/2, YMax is SY/2,
              Box = box(XMin, XMax, YMin, YMax),
              body_scene_pose(Scene, Body, X, Y, Yaw),
              (   Kind == fixed
              ->  footprint(Body, Box, pose(X, Y, Yaw), Footprint),
                  Entry = fixed(Footprint)
              ;   Entry = loose(Body, Box, pose(X, Y, Yaw))
              ) ),
            Layout).

state_footprints([], _, []).
state_footprints([Entry|Entries], Poses, [Footprint|Footprints]) :-
    entry_footprint(Entry, Poses, Footprint),
    state_footprints(Entries, Poses, Footprints).

entry_footprint(fixed(Footprint), _, Footprint).
entry_footprint(loose(Body, Box, ScenePose), Poses, Footprint) :-
    (   memberchk(pose(Body, X, Y, Yaw), Poses)
    ->  Pose = pose(X, Y, Yaw)
    ;   Pose = ScenePose
    ),
    footprint(Body, Box, Pose, Footprint).

footprint(Body, box(XMin, XMax, YMin, YMax), Pose, fp(Body, Pose, Corners, BBox)) :-
    pose_frame(Pose, Frame),
    frame_rectangle(Frame, XMin, XMax, YMin, YMax, Corners),
    bbox(Corners, BBox).

%! body_mregions(+Scene, +Footprints, +Body, -MRegions:list) is det.
%
%  The four mRegions of movable Body in the state of Footprints, each
%  `mregion(Direction, Corners, Active, Reason, By)`: Active is `true` or `false`, Reason `none`
%  or the first that applies of `'axis-not-allowed'`, `'outside-workspace'`, `occupied`; By is
%  the occupying body or `none`.
body_mregions(Scene, Footprints, Body, MRegions) :-
    body_footprint(Footprints, Body, Footprint),
    mregion_reach(Scene, Footprint, Around),
    near_footprints(Footprints, Body, Around, Near),
    mregions_among(Scene, Footprint, Near, MRegions).

%! mregion_reach(+Scene, +Footprint, -Around) is det.
%  The bounding box of the body of Footprint grown by the mRegions' depth: what holds its
%  mRegions, so the only bodies that can occupy one are those whose boxes meet it.
mregion_reach(Scene, fp(_, _, _, bbox(X0, Y0, X1, Y1)), bbox(AX0, AY0, AX1, AY1)) :-
    mregion_depth(Scene, Depth),
    AX0 is X0-Depth, AY0 is Y0-Depth, AX1 is X1+Depth, AY1 is Y1+Depth.

%! mregions_among(+Scene, +Footprint, +Near:list, -MRegions:list) is det.
%  The four mRegions, as body_mregions/4 gives them, of the body of Footprint among the
%  footprints Near (those that may occupy them).
mregions_among(Scene, Footprint, Near, MRegions) :-
    mregion_depth(Scene, Depth),
    push_directions(Directions),
    maplist(face_region_at(Scene, Footprint, Near, Depth), Directions, MRegions).

face_region_at(Scene, Footprint, Near, Depth, Direction, MRegion) :-
    face_region(Scene, Footprint, Near, Direction, Depth, MRegion).

%! face_region(+Scene, +Footprint, +Near:list, +Direction, +Depth, -MRegion) is det.
%  The region Depth deep beside the face behind a push along Direction of the body of
%  Footprint, with its status among Near as an mRegion has it (an mRegion is mregion_depth/2
%  deep).
face_region(Scene, fp(Body, Pose, _, _), Near, Direction, Depth, MRegion) :-
    body_size(Scene, Body, SX, SY),
    pose_frame(Pose, Frame),
    HX is SX / 2, HY is SY / 2,
    mregion(Scene, Body, Near, Frame, HX, HY, Depth, Direction, MRegion).

%  mregion(+Scene, +Body, +Near, +Frame, +HX, +HY, +Depth, +Direction, -MRegion): the mRegion
%  along Direction of Body (half sizes HX, HY, in Frame), Near its neighbours.
mregion(Scene, Body, Near, Frame, HX, HY, Depth, D, mregion(D, Corners, Active, Reason, By)) :-
    frame_mregion(Frame, HX, HY, Depth, D, Corners, _),
    bbox(Corners, BBox),
    mregion_status(Scene, Near, Body, D, Corners, BBox, Reason, By),
    ( Reason == none -> Active = true ; Active = false ).

%  neighbours(+Footprints, +Body, +Around, -Near): the footprints of the other bodies whose
%  bounding boxes meet Around (the body's, grown by the mRegions' depth): the only bodies that
%  can occupy one of its mRegions.
neighbours([], _, _, []).
neighbours([Footprint|Footprints], Body, Around, Near) :-
    Footprint = fp(Other, _, _, BBox),
    (   Other \== Body,
        bboxes_overlap(Around, BBox)
    ->  Near = [Footprint|Near1]
    ;   Near = Near1
    ),
    neighbours(Footprints, Body, Around, Near1).

%! indexed_footprints(+Footprints, -Indexed) is det.
%
%  Footprints (of footprints/3) with an index, for body_mregions/4 to be asked about many bodies
%  of one state: each body's footprint by name, and a grid of square cells listing the
%  footprints whose bounding boxes meet each cell. Looking a body up in the list and scanning it
%  for neighbours took time in the number of bodies, for each body, so the knowledge of a state
%  took time in the square of it. Lists of at most 64 footprints are left as they are (the scan is
%  faster there). The cell is as wide as the median bounding box; a footprint that would span
%  more than 16 cells either way is kept in a list of large ones that every lookup scans.
indexed_footprints(Footprints, Footprints) :-
    \+ length_above(Footprints, 64), !.
indexed_footprints(Footprints, indexed(Array, ByName, Cell, Grid, Large)) :-
    Array =.. [footprints|Footprints],        % the I-th footprint is arg(I, Array, _)
    numbered(Footprints, 1, Names, Boxes),
    list_to_assoc(Names, ByName),
    maplist(bbox_extent, Boxes, Extents),
    msort(Extents, Sorted),
    length(Sorted, N), Middle is N // 2, nth0(Middle, Sorted, Median),
    eps(E),
    Cell is max(Median, E),
    foldl(cells_entries(Cell), Boxes, Entries, []),
    partition(small_entry, Entries, Small, LargeEntries),
    pairs_values(LargeEntries, Large),
    msort(Small, Keyed),
    group_pairs_by_key(Keyed, Groups),
    list_to_assoc(Groups, Grid).

small_entry(Key-_) :-
    Key \== large.

length_above(List, N) :-
    length(Prefix, N), append(Prefix, [_|_], List), !.

%  numbered(+Footprints, +I, -Names, -Boxes): Body-I and I-BBox for the footprints from the
%  I-th on (the index holds numbers, which sort and copy cheaply, not the footprints).
numbered([], _, [], []).
numbered([fp(Body, _, _, BBox)|Fps], I, [Body-I|Names], [I-BBox|Boxes]) :-
    I1 is I + 1,
    numbered(Fps, I1, Names, Boxes).

bbox_extent(_-bbox(X0, Y0, X1, Y1), Extent) :-
    Extent is max(X1 - X0, Y1 - Y0).

%  cells_entries(+Cell, +I-BBox, -Entries, ?Tail): Column/Row-I for every cell BBox meets, or
%  large-I for a footprint of more than 16 cells either way.
cells_entries(Cell, I-BBox, Entries, Tail) :-
    cell_range(Cell, BBox, C0, R0, C1, R1),
    (   ( C1 - C0 >= 16 ; R1 - R0 >= 16 )
    ->  Entries = [large-I|Tail]
    ;   findall(C/R-I, ( between(C0, C1, C), between(R0, R1, R) ), Entries, Tail)
    ).

cell_range(Cell, bbox(X0, Y0, X1, Y1), C0, R0, C1, R1) :-
    C0 is floor(X0 / Cell), R0 is floor(Y0 / Cell),
    C1 is floor(X1 / Cell), R1 is floor(Y1 / Cell).

%! state_view(+Scene, +State, -View) is det.
%
%  The footprints of State as a view: the scene's footprints at its own poses (indexed once per
%  load) and, laid over them, those of the movable bodies State puts elsewhere. A state that moves
%  more than 64 bodies is seen as its indexed list of footprints, which is then cheaper.
state_view(Scene, state(_, Poses), View) :-
    scene_derived(Scene, base_footprints, Base),
    scene_derived(Scene, layout_by_name, ByName),
    moved_footprints(Poses, ByName, Numbered),
    (   length_above(Numbered, 64)
    ->  footprints(Scene, state(_, Poses), Listed),
        indexed_footprints(Listed, View)
    ;   sort(1, @<, Numbered, Moved),            % in the scene's order; a body named twice once
        pairs_keys_values(Moved, Numbers, Footprints),
        pairs_keys(Footprints, Bodies),
        pairs_values(Footprints, Fps),
        pairs_keys_values(Pairs, Bodies, Numbers),
        list_to_assoc(Pairs, MovedByName),
        pairs_keys_values(MovedFps, Numbers, Fps),
        View = view(Base, MovedByName, MovedFps)
    ).

%  moved_footprints(+Poses, +ByName, -Numbered): I-(Body-Footprint) for the movable bodies of Poses
%  at a pose other than their scene's, I their place in the scene's order.
moved_footprints([], _, []).
moved_footprints([pose(Body, X, Y, Yaw)|Poses], ByName, Numbered) :-
    (   get_assoc(Body, ByName, I-loose(Body, Box, ScenePose)),
        ScenePose \== pose(X, Y, Yaw)
    ->  footprint(Body, Box, pose(X, Y, Yaw), Footprint),
        Numbered = [I-(Body-Footprint)|Numbered1]
    ;   Numbered = Numbered1
    ),
    moved_footprints(Poses, ByName, Numbered1).

%  layout_by_name(+Scene, -ByName): the AVL tree Body -> I-Entry of the scene's layout, I the
%  body's place in it.
layout_by_name(Scene, ByName) :-
    scene_derived(Scene, layout, Layout),
    foldl(numbered_entry, Layout, Pairs, 1, _),
    list_to_assoc(Pairs, ByName).

numbered_entry(Entry, Name-(I-Entry), I, I1) :-
    ( Entry = fixed(fp(Name, _, _, _)) -> true ; Entry = loose(Name, _, _) ),
    I1 is I + 1.

%  base_footprints(+Scene, -Base): the footprints at the scene's poses, indexed: `base(Index,
%  Indexed)`, Index the uniform grid of push_effects:obstacle_index/3 over the workspace (what a
%  neighbourhood is looked up in: a cell found by arg/3) and Indexed the indexed_footprints/2 of
%  the list (what a body is looked up in by name).
base_footprints(Scene, base(Index, Indexed)) :-
    scene_derived(Scene, layout, Layout),
    state_footprints(Layout, [], Listed),
    indexed_footprints(Listed, Indexed),
    workspace(Scene, X0, Y0, X1, Y1),
    obstacle_index(Listed, bbox(X0, Y0, X1, Y1), Index).

numbered_list([], _, []).
numbered_list([X|Xs], I, [I-X|Numbered]) :-
    I1 is I + 1,
    numbered_list(Xs, I1, Numbered).

%! body_footprint(+Footprints, +Body, -Footprint) is semidet.
%  Body's footprint, in a list of footprints/3, its indexed_footprints/2 or a state_view/3.
body_footprint(view(base(_, Indexed), MovedByName, MovedFps), Body, Footprint) :- !,
    (   get_assoc(Body, MovedByName, I)
    ->  memberchk(I-Footprint, MovedFps)
    ;   body_footprint(Indexed, Body, Footprint)
    ).
body_footprint(indexed(Array, ByName, _, _, _), Body, Footprint) :- !,
    get_assoc(Body, ByName, I),
    arg(I, Array, Footprint).
body_footprint(Footprints, Body, Footprint) :-
    Footprint = fp(Body, _, _, _),
    memberchk(Footprint, Footprints).

%! near_footprints(+Footprints, +Body, +Around, -Near) is det.
%
%  The footprints of the bodies other than Body whose bounding boxes meet the box Around (the only
%  ones that can overlap a region inside it), in the scene's order, in a list of footprints, its
%  index or a view.
near_footprints(Footprints, Body, Around, Near) :-
    neighbourhood(Footprints, Body, Around, Near),
    (   recording_
    ->  assertz(recorded_(Body-Around))
    ;   true
    ).

neighbourhood(view(base(Index, _), MovedByName, MovedFps), Body, Around, Near) :- !,
    numbered_obstacles(Index, Around, Based),
    not_moved(Based, MovedByName, Kept),
    meeting(MovedFps, Around, Moved),
    append(Kept, Moved, Found),
    keysort(Found, Sorted),
    pairs_values(Sorted, Candidates),
    neighbours(Candidates, Body, Around, Near).
neighbourhood(indexed(Array, _, Cell, Grid, Large), Body, Around, Near) :- !,
    indexed_near(indexed(Array, _, Cell, Grid, Large), Around, Numbers),
    foldl(nth_footprint(Array), Numbers, Candidates, []),
    neighbours(Candidates, Body, Around, Near).
neighbourhood(Footprints, Body, Around, Near) :-
    neighbours(Footprints, Body, Around, Near).

%! recorded_neighbourhoods(+Footprints, :Goal, -Record) is semidet.
%
%  Run Goal once and record the neighbourhoods it asks near_footprints/4 for: Record =
%  `neighbourhoods(Asked, Digest)`, Asked `Body-Around` for each body asked about, Around the
%  bounding box of the boxes asked about it, and Digest the variant_sha1/2 of the bodies and
%  poses each Around holds in the state of Footprints. Whatever Goal computes from that state
%  through near_footprints/4 alone (and from what never moves), it computes again in any state in
%  which same_neighbourhoods/2 holds for Record: what a box holds is what the larger Around holds
%  that meets it. Not reentrant: Goal may not record itself.
recorded_neighbourhoods(Footprints, Goal, neighbourhoods(Asked, Digest)) :-
    retractall(recorded_(_)),
    setup_call_cleanup(assertz(recording_), once(Goal), retractall(recording_)),
    findall(Q, retract(recorded_(Q)), Queries),
    msort(Queries, Sorted),
    group_pairs_by_key(Sorted, Grouped),
    maplist(united_boxes, Grouped, Asked),
    neighbourhoods_digest(Footprints, Asked, Digest).

united_boxes(Body-[Box|Boxes], Body-Around) :-
    foldl(bbox_union, Boxes, Box, Around).

bbox_union(bbox(AX0, AY0, AX1, AY1), bbox(BX0, BY0, BX1, BY1), bbox(X0, Y0, X1, Y1)) :-
    X0 is min(AX0, BX0), Y0 is min(AY0, BY0), X1 is max(AX1, BX1), Y1 is max(AY1, BY1).

%! same_neighbourhoods(+Footprints, +Record) is semidet.
%  The neighbourhoods of Record (recorded_neighbourhoods/3) hold the same bodies at the same
%  poses in the state of Footprints as when Record was made.
same_neighbourhoods(Footprints, neighbourhoods(Asked, Digest)) :-
    neighbourhoods_digest(Footprints, Asked, Digest).

neighbourhoods_digest(Footprints, Asked, Digest) :-
    maplist(neighbourhood_poses(Footprints), Asked, Found),
    variant_sha1(Found, Digest).

neighbourhood_poses(Footprints, Body-Around, Poses) :-
    neighbourhood(Footprints, Body, Around, Near),
    maplist(footprint_pose, Near, Poses).

footprint_pose(fp(Body, Pose, _, _), Body-Pose).

not_moved([], _, []).
not_moved([I-Fp|Numbered], MovedByName, Kept) :-
    Fp = fp(Body, _, _, _),
    (   get_assoc(Body, MovedByName, _)
    ->  Kept = Kept1
    ;   Kept = [I-Fp|Kept1]
    ),
    not_moved(Numbered, MovedByName, Kept1).

meeting([], _, []).
meeting([I-Fp|Numbered], Around, Meeting) :-
    Fp = fp(_, _, _, BBox),
    (   bboxes_overlap(Around, BBox)
    ->  Meeting = [I-Fp|Meeting1]
    ;   Meeting = Meeting1
    ),
    meeting(Numbered, Around, Meeting1).

%  indexed_near(+Indexed, +Around, -Numbers): the numbers of the footprints listed in the cells
%  Around meets, and the large ones, ascending.
indexed_near(indexed(_, _, Cell, Grid, Large), Around, Numbers) :-
    cell_range(Cell, Around, C0, R0, C1, R1),
    findall(I, ( between(C0, C1, C), between(R0, R1, R),
                 get_assoc(C/R, Grid, Is), member(I, Is) ), Found, Large),
    sort(Found, Numbers).

numbered_footprint(Array, I, [I-Footprint|Tail], Tail) :-
    arg(I, Array, Footprint).

nth_footprint(Array, I, [Footprint|Tail], Tail) :-
    arg(I, Array, Footprint).

mregion_status(Scene, _, Body, D, _, _, 'axis-not-allowed', none) :-
    direction_axis(D, Axis),
    \+ body_push_axis(Scene, Body, Axis), !.
mregion_status(Scene, _, _, _, _, BBox, 'outside-workspace', none) :-
    contact_slop(Slop),
    \+ bbox_inside_workspace(Scene, BBox, Slop), !.
mregion_status(_, Near, _, _, Corners, BBox, occupied, By) :-
    occupants(Near, Corners, BBox, Occupants),
    Occupants \== [], !,
    main_occupant(BBox, Occupants, By).
mregion_status(_, _, _, _, _, _, none, none).

%  occupants(+Near, +Corners, +BBox, -Occupants): `Body-BBox` of the footprints of Near that
%  overlap the mRegion of Corners and BBox, in the order of Near.
occupants([], _, _, []).
occupants([fp(Other, _, OtherCorners, OtherBBox)|Near], Corners, BBox, Occupants) :-
    contact_slop(Slop),
    (   bboxes_overlap(BBox, OtherBBox, Slop),
        (   axis_aligned(Corners), axis_aligned(OtherCorners)
        ->  true                              % the boxes are the rectangles: decided
        ;   edge_axes_overlap(Corners, OtherCorners, Slop)
        )
    ->  Occupants = [Other-OtherBBox|Occupants1]
    ;   Occupants = Occupants1
    ),
    occupants(Near, Corners, BBox, Occupants1).

%  main_occupant(+BBox, +Occupants, -By): of the bodies that overlap the mRegion, the one whose
%  bounding box covers most of the mRegion's (exact for bodies aligned with it, which is what
%  walls and doors are; the first of them on a tie): the one an answer names. Whether the
%  mRegion is occupied at all is decided exactly, by rectangles_overlap/2.
main_occupant(_, [By-_], By) :- !.
main_occupant(BBox, Occupants, By) :-
    foldl(larger_overlap(BBox), Occupants, (-1.0)-none, _-By).

larger_overlap(bbox(X0, Y0, X1, Y1), Other-bbox(OX0, OY0, OX1, OY1), Best-Found, Result) :-
    Area is max(0.0, min(X1, OX1) - max(X0, OX0)) * max(0.0, min(Y1, OY1) - max(Y0, OY0)),
    ( Area > Best -> Result = Area-Other ; Result = Best-Found ).

%! mregion_polygon(+Pose, +Size, +Radius, +Direction, -Corners, -Face) is det.
%
%  The mRegion rectangle for pushing a body of Size = size(SX, SY) at Pose = pose(X, Y, Yaw)
%  along Direction, for a robot of Radius; Face names the body face it lies beside.
mregion_polygon(Pose, size(SX, SY), Radius, D, Corners, Face) :-
    mregion_depth_radii(Radii),
    HX is SX / 2, HY is SY / 2, Depth is Radii * Radius,
    pose_frame(Pose, Frame),
    frame_mregion(Frame, HX, HY, Depth, D, Corners, Face).

%  frame_mregion(+Frame, +HX, +HY, +Depth, +Direction, -Corners, -Face): the mRegion along
%  Direction of a body of half sizes HX, HY in Frame, Depth deep, beside the body's face Face.
frame_mregion(Frame, HX, HY, Depth, D, Corners, Face) :-
    local_mregion(D, HX, HY, Depth, XMin, XMax, YMin, YMax, Face),
    frame_rectangle(Frame, XMin, XMax, YMin, YMax, Corners).

local_mregion('+x', HX, HY, D, XMin, XMax, YMin, YMax, '-x') :-
    XMin is -HX-D, XMax is -HX, YMin is -HY, YMax is HY.
local_mregion('-x', HX, HY, D, XMin, XMax, YMin, YMax, '+x') :-
    XMin is HX, XMax is HX+D, YMin is -HY, YMax is HY.
local_mregion('+y', HX, HY, D, XMin, XMax, YMin, YMax, '-y') :-
    XMin is -HX, XMax is HX, YMin is -HY-D, YMax is -HY.
local_mregion('-y', HX, HY, D, XMin, XMax, YMin, YMax, '+y') :-
    XMin is -HX, XMax is HX, YMin is HY, YMax is HY+D.

%! inside_workspace(+Scene, +X, +Y) is semidet.
%  The point lies inside the scene's workspace (within the tolerance).
inside_workspace(Scene, X, Y) :-
    eps(E),
    bbox_inside_workspace(Scene, bbox(X, Y, X, Y), E).

bbox_inside_workspace(Scene, bbox(MinX, MinY, MaxX, MaxY), E) :-
    workspace(Scene, X0, Y0, X1, Y1),
    MinX >= X0 - E, MaxX =< X1 + E, MinY >= Y0 - E, MaxY =< Y1 + E.
