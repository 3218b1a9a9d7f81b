:- module(mregions,
    [ push_direction/1,          % ?Direction
      footprints/3,              % +Scene, +State, -Footprints
      body_mregions/4,           % +Scene, +Footprints, +Body, -MRegions
      mregion_polygon/6,         % +Pose, +Size, +Radius, +Direction, -Corners, -Face
      rectangles_overlap/2,      % +CornersA, +CornersB
      point_in_rectangle/3,      % +X, +Y, +Corners
      inside_workspace/3         % +Scene, +X, +Y
    ]).
/** <module> Manipulation regions (mRegions) of the movable bodies in a state

For a push along direction D of a body's own frame (`'+x'`, `'-x'`, `'+y'`, `'-y'`) the robot
stands beside the opposite face: the mRegion is the rectangle as wide as that face and as deep as
the robot (2 radius), in world coordinates for the body's pose in the state. It is active when
its axis is allowed for the body, it lies inside the workspace and no other body overlaps it with
positive area (separating-axis test of oriented rectangles, after a bounding-box prefilter).
Touching is not occupying: a box against a wall keeps its mRegions along the wall.

States are `state(robot(X, Y, Yaw), Poses)` with Poses a list of `pose(Body, X, Y, Yaw)`; a body
without a pose stands where the scene put it. Polygons are lists of `[X, Y]` corners,
counter-clockwise.
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(scene_kb).

%! push_direction(?Direction) is nondet.
%  The four push directions in the body frame, in the order answers list them.
push_direction('+x').
push_direction('-x').
push_direction('+y').
push_direction('-y').

direction_axis('+x', x).
direction_axis('-x', x).
direction_axis('+y', y).
direction_axis('-y', y).

%  Tolerance (metres) below which overlaps and protrusions count as touching.
eps(1.0e-6).

%! footprints(+Scene, +State, -Footprints:list) is det.
%
%  Every body's pose and rectangle in State: `fp(Body, Pose, Corners, bbox(MinX, MinY, MaxX,
%  MaxY))`, in the scene's body order. Fixed bodies stand at their scene pose whatever State
%  says; their rectangles are computed once per load of the scene.
footprints(Scene, state(_, Poses), Footprints) :-
    fixed_footprints(Scene, Fixed),
    findall(Footprint,
            ( body(Scene, Body, Kind),
              (   Kind == fixed
              ->  Footprint = fp(Body, _, _, _),
                  memberchk(Footprint, Fixed)
              ;   state_pose(Scene, Poses, Body, Pose),
                  footprint(Scene, Body, Pose, Footprint)
              ) ),
            Footprints).

:- dynamic fixed_footprints_/3.

fixed_footprints(Scene, Fixed) :-
    scene_loaded(Scene, Generation),
    (   fixed_footprints_(Scene, Generation, Fixed0)
    ->  Fixed = Fixed0
    ;   findall(Footprint,
                ( body(Scene, Body, fixed),
                  body_scene_pose(Scene, Body, X, Y, Yaw),
                  footprint(Scene, Body, pose(X, Y, Yaw), Footprint) ),
                Fixed),
        retractall(fixed_footprints_(Scene, _, _)),
        assertz(fixed_footprints_(Scene, Generation, Fixed))
    ).

footprint(Scene, Body, Pose, fp(Body, Pose, Corners, BBox)) :-
    body_size(Scene, Body, SX, SY),
    rectangle(Pose, [-SX/2, SX/2, -SY/2, SY/2], Corners),
    bbox(Corners, BBox).

state_pose(_, Poses, Body, pose(X, Y, Yaw)) :-
    memberchk(pose(Body, X, Y, Yaw), Poses), !.
state_pose(Scene, _, Body, pose(X, Y, Yaw)) :-
    body_scene_pose(Scene, Body, X, Y, Yaw).

%! body_mregions(+Scene, +Footprints, +Body, -MRegions:list) is det.
%
%  The four mRegions of movable Body in the state of Footprints, each
%  `mregion(Direction, Corners, Active, Reason, By)`: Active is `true` or `false`, Reason `none`
%  or the first that applies of `'axis-not-allowed'`, `'outside-workspace'`, `occupied`; By is
%  the occupying body or `none`.
body_mregions(Scene, Footprints, Body, MRegions) :-
    memberchk(fp(Body, Pose, _, bbox(X0, Y0, X1, Y1)), Footprints),
    body_size(Scene, Body, SX, SY),
    robot_radius(Scene, Radius),
    Reach is 2 * Radius,
    neighbours(Footprints, Body, bbox(X0-Reach, Y0-Reach, X1+Reach, Y1+Reach), Near),
    findall(mregion(D, Corners, Active, Reason, By),
            ( push_direction(D),
              mregion_polygon(Pose, size(SX, SY), Radius, D, Corners, _),
              bbox(Corners, BBox),
              mregion_status(Scene, Near, Body, D, Corners, BBox, Reason, By),
              ( Reason == none -> Active = true ; Active = false ) ),
            MRegions).

%  neighbours(+Footprints, +Body, +Around, -Near): the footprints of the other bodies whose
%  bounding boxes meet Around (the body's, grown by the mRegions' depth): the only bodies that
%  can occupy one of its mRegions.
neighbours(Footprints, Body, bbox(AX0, AY0, AX1, AY1), Near) :-
    X0 is AX0, Y0 is AY0, X1 is AX1, Y1 is AY1,
    include(near(Body, bbox(X0, Y0, X1, Y1)), Footprints, Near).

near(Body, Around, fp(Other, _, _, BBox)) :-
    Other \== Body,
    bboxes_overlap(Around, BBox).

mregion_status(Scene, _, Body, D, _, _, 'axis-not-allowed', none) :-
    direction_axis(D, Axis),
    \+ body_push_axis(Scene, Body, Axis), !.
mregion_status(Scene, _, _, _, _, BBox, 'outside-workspace', none) :-
    \+ bbox_inside_workspace(Scene, BBox), !.
mregion_status(_, Near, _, _, Corners, BBox, occupied, By) :-
    findall(Other-OtherBBox,
            ( member(fp(Other, _, OtherCorners, OtherBBox), Near),
              bboxes_overlap(BBox, OtherBBox),
              rectangles_overlap(Corners, OtherCorners) ),
            Occupants),
    Occupants \== [], !,
    main_occupant(BBox, Occupants, By).
mregion_status(_, _, _, _, _, _, none, none).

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
    HX is SX / 2, HY is SY / 2, Depth is 2 * Radius,
    local_mregion(D, HX, HY, Depth, Box, Face),
    rectangle(Pose, Box, Corners).

local_mregion('+x', HX, HY, D, [-HX-D, -HX, -HY, HY], '-x').
local_mregion('-x', HX, HY, D, [HX, HX+D, -HY, HY], '+x').
local_mregion('+y', HX, HY, D, [-HX, HX, -HY-D, -HY], '-y').
local_mregion('-y', HX, HY, D, [-HX, HX, HY, HY+D], '+y').

%  rectangle(+Pose, +[XMin, XMax, YMin, YMax], -Corners): a rectangle of the body frame in
%  world coordinates, counter-clockwise from the body frame's (XMin, YMin) corner.
rectangle(pose(X, Y, Yaw), [A0, A1, B0, B1], Corners) :-
    C is cos(Yaw), S is sin(Yaw),
    XMin is A0, XMax is A1, YMin is B0, YMax is B1,
    maplist(to_world(X, Y, C, S), [XMin-YMin, XMax-YMin, XMax-YMax, XMin-YMax], Corners).

to_world(X, Y, C, S, LX-LY, [WX, WY]) :-
    WX is X + C*LX - S*LY,
    WY is Y + S*LX + C*LY.

bbox([[X0, Y0], [X1, Y1], [X2, Y2], [X3, Y3]], bbox(MinX, MinY, MaxX, MaxY)) :-
    MinX is min(min(X0, X1), min(X2, X3)), MaxX is max(max(X0, X1), max(X2, X3)),
    MinY is min(min(Y0, Y1), min(Y2, Y3)), MaxY is max(max(Y0, Y1), max(Y2, Y3)).

bboxes_overlap(bbox(AX0, AY0, AX1, AY1), bbox(BX0, BY0, BX1, BY1)) :-
    eps(E),
    AX0 < BX1 - E, BX0 < AX1 - E,
    AY0 < BY1 - E, BY0 < AY1 - E.

%! rectangles_overlap(+CornersA, +CornersB) is semidet.
%
%  The rectangles overlap with positive area (more than the tolerance along every separating
%  axis); rectangles that only touch do not.
rectangles_overlap(A, B) :-
    axis_aligned(A), axis_aligned(B), !,  % walls, doors and unturned boxes: the boxes decide
    bbox(A, BoxA), bbox(B, BoxB),
    bboxes_overlap(BoxA, BoxB).
rectangles_overlap(A, B) :-
    edge_axis(A, 1, AxisA1), edge_axis(A, 2, AxisA2),
    edge_axis(B, 1, AxisB1), edge_axis(B, 2, AxisB2),
    forall(member(Axis, [AxisA1, AxisA2, AxisB1, AxisB2]), projections_overlap(Axis, A, B)).

%  axis_aligned(+Corners): the rectangle's edges run along the world axes, so it equals its
%  bounding box.
axis_aligned([[X0, Y0], [X1, Y1]|_]) :-
    eps(E),
    ( abs(X1 - X0) =< E -> true ; abs(Y1 - Y0) =< E ).

edge_axis([P0, P1, P2|_], I, [NX, NY]) :-
    ( I =:= 1 -> [X0, Y0] = P0, [X1, Y1] = P1 ; [X0, Y0] = P1, [X1, Y1] = P2 ),
    L is sqrt((X1-X0)**2 + (Y1-Y0)**2),
    NX is -(Y1-Y0) / L, NY is (X1-X0) / L.

projections_overlap(Axis, A, B) :-
    projection(Axis, A, AMin, AMax),
    projection(Axis, B, BMin, BMax),
    eps(E),
    AMin < BMax - E, BMin < AMax - E.

projection([NX, NY], [[X0, Y0], [X1, Y1], [X2, Y2], [X3, Y3]], Min, Max) :-
    P0 is NX*X0 + NY*Y0, P1 is NX*X1 + NY*Y1, P2 is NX*X2 + NY*Y2, P3 is NX*X3 + NY*Y3,
    Min is min(min(P0, P1), min(P2, P3)),
    Max is max(max(P0, P1), max(P2, P3)).

%! point_in_rectangle(+X, +Y, +Corners) is semidet.
%
%  (X, Y) lies in the rectangle or on its border (within the tolerance).
point_in_rectangle(X, Y, [[X0, Y0], [X1, Y1], _, [X3, Y3]]) :-
    eps(E),
    UX is X1-X0, UY is Y1-Y0, VX is X3-X0, VY is Y3-Y0,
    PX is X-X0, PY is Y-Y0,
    LU is sqrt(UX*UX + UY*UY), LV is sqrt(VX*VX + VY*VY),
    A is (PX*UX + PY*UY) / LU, B is (PX*VX + PY*VY) / LV,
    A >= -E, A =< LU + E, B >= -E, B =< LV + E.

%! inside_workspace(+Scene, +X, +Y) is semidet.
%  The point lies inside the scene's workspace (within the tolerance).
inside_workspace(Scene, X, Y) :-
    bbox_inside_workspace(Scene, bbox(X, Y, X, Y)).

bbox_inside_workspace(Scene, bbox(MinX, MinY, MaxX, MaxY)) :-
    workspace(Scene, X0, Y0, X1, Y1),
    eps(E),
    MinX >= X0 - E, MaxX =< X1 + E, MinY >= Y0 - E, MaxY =< Y1 + E.
