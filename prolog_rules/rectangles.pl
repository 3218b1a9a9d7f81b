:- module(rectangles,
    [ pose_frame/2,              % +Pose, -Frame
      frame_rectangle/6,         % +Frame, +XMin, +XMax, +YMin, +YMax, -Corners
      frame_axis/3,              % +Frame, +Direction, -Unit
      bbox/2,                    % +Corners, -BBox
      bboxes_overlap/2,          % +BBoxA, +BBoxB
      bboxes_overlap/3,          % +BBoxA, +BBoxB, +Depth
      axis_aligned/1,            % +Corners
      rectangles_overlap/2,      % +CornersA, +CornersB
      rectangles_overlap/3,      % +CornersA, +CornersB, +Depth
      edge_axes_overlap/3,       % +CornersA, +CornersB, +Depth
      contact_slop/1,            % -Metres
      first_contact/5,           % +Moving, +Unit, +Obstacle, +Slop, -Distance
      exit_distance/4,           % +Corners, +Unit, +Bounds, -Distance
      point_in_rectangle/3,      % +X, +Y, +Corners
      eps/1                      % -Tolerance
    ]).
/** <module> Planar rectangles: the geometry the rules of mRegions and pushes share

Rectangles are lists of four `[X, Y]` corners, counter-clockwise; a body's frame is
`frame(X, Y, Cos, Sin)` of its pose, so that the rectangles of one body share one cos and sin.
Overlap means positive area (more than the tolerance eps/1 along every separating axis);
rectangles that only touch do not overlap. Bounding boxes are `bbox(MinX, MinY, MaxX, MaxY)`.
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(apply)).
:- use_module(library(lists)).

%! eps(-Tolerance) is det.
%  The tolerance (metres) below which overlaps and protrusions count as touching. Its calls are
%  compiled to the constant (the rules ask for it some hundred thousand times a second).
eps(1.0e-6).

goal_expansion(eps(E), E = Tolerance) :-
    eps(Tolerance).

%! pose_frame(+Pose, -Frame) is det.
%  `frame(X, Y, Cos, Sin)` of a body at Pose = pose(X, Y, Yaw).
pose_frame(pose(X, Y, Yaw), frame(X, Y, C, S)) :-
    C is cos(Yaw), S is sin(Yaw).

%! frame_rectangle(+Frame, +XMin, +XMax, +YMin, +YMax, -Corners) is det.
%  A rectangle of the body frame in world coordinates, counter-clockwise from the body frame's
%  (XMin, YMin) corner.
frame_rectangle(frame(X, Y, C, S), XMin, XMax, YMin, YMax,
                [[X0, Y0], [X1, Y1], [X2, Y2], [X3, Y3]]) :-
    X0 is X + C*XMin - S*YMin, Y0 is Y + S*XMin + C*YMin,
    X1 is X + C*XMax - S*YMin, Y1 is Y + S*XMax + C*YMin,
    X2 is X + C*XMax - S*YMax, Y2 is Y + S*XMax + C*YMax,
    X3 is X + C*XMin - S*YMax, Y3 is Y + S*XMin + C*YMax.

%! frame_axis(+Frame, +Direction, -Unit) is det.
%  The world unit vector `[UX, UY]` of the body-frame Direction `'+x'`, `'-x'`, `'+y'` or `'-y'`.
frame_axis(frame(_, _, C, S), '+x', [C, S]).
frame_axis(frame(_, _, C, S), '-x', [UX, UY]) :- UX is -C, UY is -S.
frame_axis(frame(_, _, C, S), '+y', [UX, C]) :- UX is -S.
frame_axis(frame(_, _, C, S), '-y', [S, UY]) :- UY is -C.

%! bbox(+Corners, -BBox) is det.
bbox([[X0, Y0], [X1, Y1], [X2, Y2], [X3, Y3]], bbox(MinX, MinY, MaxX, MaxY)) :-
    MinX is min(min(X0, X1), min(X2, X3)), MaxX is max(max(X0, X1), max(X2, X3)),
    MinY is min(min(Y0, Y1), min(Y2, Y3)), MaxY is max(max(Y0, Y1), max(Y2, Y3)).

%! bboxes_overlap(+BBoxA, +BBoxB) is semidet.
%! bboxes_overlap(+BBoxA, +BBoxB, +Depth) is semidet.
%  The boxes overlap by more than the tolerance (or Depth) along both axes.
bboxes_overlap(A, B) :-
    eps(E),
    bboxes_overlap(A, B, E).

bboxes_overlap(bbox(AX0, AY0, AX1, AY1), bbox(BX0, BY0, BX1, BY1), E) :-
    AX0 < BX1 - E, BX0 < AX1 - E,
    AY0 < BY1 - E, BY0 < AY1 - E.

%! rectangles_overlap(+CornersA, +CornersB) is semidet.
%! rectangles_overlap(+CornersA, +CornersB, +Depth) is semidet.
%
%  The rectangles overlap with positive area: by more than the tolerance (or Depth) along every
%  separating axis; rectangles that only touch do not.
rectangles_overlap(A, B) :-
    eps(E),
    rectangles_overlap(A, B, E).

rectangles_overlap(A, B, Depth) :-
    axis_aligned(A), axis_aligned(B), !,  % walls, doors and unturned boxes: the boxes decide
    bbox(A, BoxA), bbox(B, BoxB),
    bboxes_overlap(BoxA, BoxB, Depth).
rectangles_overlap(A, B, Depth) :-
    edge_axes_overlap(A, B, Depth).

%! edge_axes_overlap(+CornersA, +CornersB, +Depth) is semidet.
%  The projections of the rectangles overlap by more than Depth on the four axes normal to
%  their edges: no separating axis.
edge_axes_overlap(A, B, Depth) :-
    edge_axes(A, B, Axes),
    forall(member(Axis, Axes), projections_overlap(Axis, A, B, Depth)).

%! contact_slop(-Metres) is det.
%  The depth of overlap that still counts as touching: a box pushed along a wall in the physics
%  lies a little inside it, and has not come to occupy what it slides along.
contact_slop(0.005).

%! axis_aligned(+Corners) is semidet.
%  The rectangle's edges run along the world axes, so it equals its bounding box.
axis_aligned([[X0, Y0], [X1, Y1]|_]) :-
    eps(E),
    ( abs(X1 - X0) =< E -> true ; abs(Y1 - Y0) =< E ).

edge_axes(A, B, [AxisA1, AxisA2, AxisB1, AxisB2]) :-
    edge_axis(A, 1, AxisA1), edge_axis(A, 2, AxisA2),
    edge_axis(B, 1, AxisB1), edge_axis(B, 2, AxisB2).

edge_axis([P0, P1, P2|_], I, [NX, NY]) :-
    ( I =:= 1 -> [X0, Y0] = P0, [X1, Y1] = P1 ; [X0, Y0] = P1, [X1, Y1] = P2 ),
    L is sqrt((X1-X0)**2 + (Y1-Y0)**2),
    NX is -(Y1-Y0) / L, NY is (X1-X0) / L.

projections_overlap(Axis, A, B, Depth) :-
    projection(Axis, A, AMin, AMax),
    projection(Axis, B, BMin, BMax),
    AMin < BMax - Depth, BMin < AMax - Depth.

projection([NX, NY], [[X0, Y0], [X1, Y1], [X2, Y2], [X3, Y3]], Min, Max) :-
    P0 is NX*X0 + NY*Y0, P1 is NX*X1 + NY*Y1, P2 is NX*X2 + NY*Y2, P3 is NX*X3 + NY*Y3,
    Min is min(min(P0, P1), min(P2, P3)),
    Max is max(max(P0, P1), max(P2, P3)).

%! first_contact(+Moving, +Unit, +Obstacle, +Slop, -Distance) is semidet.
%
%  Rectangle Moving, translated along the unit vector Unit = [UX, UY], comes to overlap rectangle
%  Obstacle by more than Slop (contact_slop/1, say); Distance is how far it moves until the two
%  touch (0 when they already do). Fails when it never overlaps it by more than Slop. Separating
%  axes of moving convex polygons: on every edge normal the projections overlap during an
%  interval of the distance moved, and the rectangles where all those intervals meet.
first_contact(A, [UX, UY], B, Slop, Distance) :-
    edge_axes(A, B, Axes),
    overlap_interval(Axes, A, B, UX, UY, Slop, -inf, inf, -inf, Low, High, Touch),
    High > 0.0,
    Low < High,
    Distance is max(0.0, Touch).

%  overlap_interval(+Axes, +A, +B, +UX, +UY, +Slop, +Low0, +High0, +Touch0, -Low, -High, -Touch):
%  (Low, High) the distances at which A overlaps B by more than Slop on every axis, Touch the
%  distance from which their projections meet on every axis.
overlap_interval([], _, _, _, _, _, Low, High, Touch, Low, High, Touch).
overlap_interval([[NX, NY]|Axes], A, B, UX, UY, Slop, Low0, High0, Touch0, Low, High, Touch) :-
    projection([NX, NY], A, AMin, AMax),
    projection([NX, NY], B, BMin, BMax),
    V is NX*UX + NY*UY,
    (   abs(V) < 1.0e-12
    ->  AMin < BMax - Slop, BMin < AMax - Slop,      % no motion along this axis: overlap or never
        Low1 = Low0, High1 = High0, Touch1 = Touch0
    ;   Enter is (BMin + Slop - AMax) / V,
        Leave is (BMax - Slop - AMin) / V,
        Low1 is max(Low0, min(Enter, Leave)),
        High1 is min(High0, max(Enter, Leave)),
        Meet is min((BMin - AMax) / V, (BMax - AMin) / V),
        Touch1 is max(Touch0, Meet)
    ),
    Low1 < High1,
    overlap_interval(Axes, A, B, UX, UY, Slop, Low1, High1, Touch1, Low, High, Touch).

%! exit_distance(+Corners, +Unit, +Bounds, -Distance) is det.
%
%  How far the rectangle can move along Unit before a corner leaves Bounds = bbox(X0, Y0, X1, Y1)
%  (0 when one already lies beyond it on that side).
exit_distance(Corners, [UX, UY], bbox(X0, Y0, X1, Y1), Distance) :-
    foldl(corner_exit(UX, UY, X0, Y0, X1, Y1), Corners, inf, Found),
    Distance is max(0.0, Found).

corner_exit(UX, UY, X0, Y0, X1, Y1, [X, Y], D0, D) :-
    axis_exit(UX, X, X0, X1, DX),
    axis_exit(UY, Y, Y0, Y1, DY),
    D is min(D0, min(DX, DY)).

axis_exit(U, P, Min, Max, D) :-
    (   U > 1.0e-12 -> D is (Max - P) / U
    ;   U < -1.0e-12 -> D is (Min - P) / U
    ;   D = inf
    ).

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
