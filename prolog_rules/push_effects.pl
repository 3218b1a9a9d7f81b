:- module(push_effects,
    [ obstacle_index/3,        % +Obstacles, +Workspace, -Index
      indexed_obstacles/3,     % +Index, +BBox, -Obstacles
      push_travel/6,           % +Footprint, +Direction, +Index, +Workspace, -Travel, -StoppedBy
      useful_push/3,           % +Active, +Travel, -Useful
      min_travel/1             % -Metres
    ]).
/** <module> Push effects: how far a push along each direction can carry a body

A push along Direction (`'+x'`, `'-x'`, `'+y'`, `'-y'` of the body's own frame) slides the body
along that axis until its swept footprint meets an obstacle or would leave the workspace. The
obstacles are what no push can move (classification:travel_obstacles/2: the fixed bodies and the
bodies too heavy or jammed); movable bodies do not stop a push, since the robot pushes them along.
Travel is the distance to the first contact, StoppedBy `body(Name)` of the obstacle met or
`workspace_edge`.

A push is useful when the robot can stand in its mRegion (the mRegion is active) and the push
has travel: at least min_travel/1, so that a box resting against a wall is not "pushed" into it.
Overlaps up to rectangles:contact_slop/1 count as touching: a box that slid along a wall in the
physics lies a little inside it, and may go on sliding along it.

The obstacles are kept in a uniform grid of cells (obstacle_index/3), so that a push looks only
at the obstacles in the cells its sweep crosses: a scene's cost grows with its size, not with the
product of its bodies and walls.
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(apply)).
:- use_module(library(assoc)).
:- use_module(library(lists)).
:- use_module(library(pairs)).
:- use_module(rectangles).

%! min_travel(-Metres) is det.
%  The least travel that makes a push useful.
min_travel(0.01).

%! obstacle_index(+Obstacles, +Workspace, -Index) is det.
%
%  Obstacles (footprints `fp(Body, Pose, Corners, BBox)`, mregions:footprints/3) in a grid over
%  Workspace (`bbox(XMin, YMin, XMax, YMax)`) of about one obstacle per cell; each obstacle is
%  listed in every cell its bounding box meets.
obstacle_index(Obstacles, bbox(X0, Y0, X1, Y1), index(X0, Y0, Cell, Cells)) :-
    length(Obstacles, N),
    Cell is max(0.25, sqrt((X1 - X0) * (Y1 - Y0) / max(1, N))),
    findall(Key-(I-Footprint),
            ( nth1(I, Obstacles, Footprint),
              Footprint = fp(_, _, _, BBox),
              cell_range(index(X0, Y0, Cell, _), BBox, CX0, CY0, CX1, CY1),
              between(CX0, CX1, CX), between(CY0, CY1, CY),
              Key = CX-CY ),
            Entries),
    keysort(Entries, Sorted),
    group_pairs_by_key(Sorted, Grouped),
    list_to_assoc(Grouped, Cells).

cell_range(index(X0, Y0, Cell, _), bbox(MinX, MinY, MaxX, MaxY), CX0, CY0, CX1, CY1) :-
    CX0 is floor((MinX - X0) / Cell), CX1 is floor((MaxX - X0) / Cell),
    CY0 is floor((MinY - Y0) / Cell), CY1 is floor((MaxY - Y0) / Cell).

%! indexed_obstacles(+Index, +BBox, -Obstacles) is det.
%  The obstacles of Index listed in the cells that BBox meets, each once, in Index's order: all
%  that can overlap BBox, and a few that do not.
indexed_obstacles(Index, BBox, Footprints) :-
    Index = index(_, _, _, Cells),
    cell_range(Index, BBox, CX0, CY0, CX1, CY1),
    findall(Entry, ( between(CX0, CX1, CX), between(CY0, CY1, CY),
                     get_assoc(CX-CY, Cells, Entries), member(Entry, Entries) ),
            Found),
    sort(1, @<, Found, Unique),
    pairs_values(Unique, Footprints).

%! push_travel(+Footprint, +Direction, +Index, +Workspace, -Travel, -StoppedBy) is det.
%
%  Footprint `fp(Body, Pose, Corners, BBox)` pushed along Direction travels Travel metres before
%  it meets an obstacle of Index (obstacle_index/3) or leaves Workspace; StoppedBy is
%  `body(Obstacle)` or `workspace_edge`.
push_travel(fp(_, Pose, Corners, BBox), Direction, Index, Workspace, Travel, StoppedBy) :-
    pose_frame(Pose, Frame),
    frame_axis(Frame, Direction, Unit),
    contact_slop(Slop),
    exit_distance(Corners, Unit, Workspace, Edge),
    swept_bbox(BBox, Unit, Edge, Sweep),
    indexed_obstacles(Index, Sweep, Obstacles),
    foldl(nearer_contact(Corners, BBox, Unit, Slop), Obstacles,
          Edge-workspace_edge, Travel-StoppedBy).

%  swept_bbox(+BBox, +Unit, +Distance, -Sweep): the bounding box of BBox moved along Unit from 0
%  to Distance, the only place an obstacle can stop the push.
swept_bbox(bbox(X0, Y0, X1, Y1), [UX, UY], D, bbox(SX0, SY0, SX1, SY1)) :-
    DX is UX * D, DY is UY * D,
    SX0 is X0 + min(0.0, DX), SX1 is X1 + max(0.0, DX),
    SY0 is Y0 + min(0.0, DY), SY1 is Y1 + max(0.0, DY).

%  nearer_contact: the obstacle stops the push before Best0 (tested only where the sweep up to
%  the nearest contact so far meets its bounding box).
nearer_contact(Corners, BBox, Unit, Slop, fp(Obstacle, _, ObstacleCorners, ObstacleBBox),
               Best0-By0, Best-By) :-
    (   swept_bbox(BBox, Unit, Best0, Sweep),
        bboxes_overlap(Sweep, ObstacleBBox),
        first_contact(Corners, Unit, ObstacleCorners, Slop, Distance),
        Distance < Best0
    ->  Best = Distance, By = body(Obstacle)
    ;   Best = Best0, By = By0
    ).

%! useful_push(+Active, +Travel, -Useful) is det.
%  Useful is `true` when the push's mRegion is Active (`true`) and Travel is at least
%  min_travel/1, else `false`.
useful_push(Active, Travel, Useful) :-
    min_travel(Min),
    (   Active == true, Travel >= Min
    ->  Useful = true
    ;   Useful = false
    ).
