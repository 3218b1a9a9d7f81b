:- module(push_effects,
    [ obstacle_index/3,        % +Obstacles, +Workspace, -Index
      indexed_obstacles/3,     % +Index, +BBox, -Obstacles
      numbered_obstacles/3,    % +Index, +BBox, -Numbered
      push_travel/6,           % +Footprint, +Direction, +Index, +Workspace, -Travel, -StoppedBy
      unit_travel/6,           % +Footprint, +Unit, +Index, +Workspace, -Travel, -StoppedBy
      swept_bbox/5,            % +BBox, +Unit, +From, +To, -Swept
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
%  listed, numbered by its place in Obstacles, in every cell its bounding box meets. The cells
%  are the arguments of one term, row by row, so that a cell is found by arg/3.
obstacle_index(Obstacles, bbox(X0, Y0, X1, Y1), index(X0, Y0, Cell, Columns, Rows, Grid)) :-
    length(Obstacles, N),
    Cell is max(0.25, sqrt((X1 - X0) * (Y1 - Y0) / max(1, N))),
    Columns is floor((X1 - X0) / Cell) + 1,
    Rows is floor((Y1 - Y0) / Cell) + 1,
    Index = index(X0, Y0, Cell, Columns, Rows, _),
    findall(Key-(I-Footprint),
            ( nth1(I, Obstacles, Footprint),
              Footprint = fp(_, _, _, BBox),
              cell_range(Index, BBox, CX0, CY0, CX1, CY1),
              between(CY0, CY1, CY), between(CX0, CX1, CX),
              Key is CY * Columns + CX + 1 ),
            Entries),
    keysort(Entries, Sorted),
    group_pairs_by_key(Sorted, Grouped),
    Size is Columns * Rows,
    filled_cells(1, Size, Grouped, Cells),
    Grid =.. [cells|Cells].

%  filled_cells(+K, +Size, +Grouped, -Cells): the entries of cells K..Size, [] where none.
filled_cells(K, Size, _, []) :-
    K > Size, !.
filled_cells(K, Size, Grouped, [Entries|Cells]) :-
    (   Grouped = [K-Entries|Rest]
    ->  true
    ;   Entries = [], Rest = Grouped
    ),
    K1 is K + 1,
    filled_cells(K1, Size, Rest, Cells).

%  cell_range(+Index, +BBox, -CX0, -CY0, -CX1, -CY1): the cells BBox meets, within the grid.
cell_range(index(X0, Y0, Cell, Columns, Rows, _), bbox(MinX, MinY, MaxX, MaxY), CX0, CY0, CX1, CY1) :-
    LastX is Columns - 1, LastY is Rows - 1,
    CX0 is max(0, min(LastX, floor((MinX - X0) / Cell))),
    CX1 is max(0, min(LastX, floor((MaxX - X0) / Cell))),
    CY0 is max(0, min(LastY, floor((MinY - Y0) / Cell))),
    CY1 is max(0, min(LastY, floor((MaxY - Y0) / Cell))).

%! indexed_obstacles(+Index, +BBox, -Obstacles) is det.
%  The obstacles of Index listed in the cells that BBox meets, each once, in Index's order: all
%  that can overlap BBox, and a few that do not.
indexed_obstacles(Index, BBox, Footprints) :-
    numbered_obstacles(Index, BBox, Numbered),
    pairs_values(Numbered, Footprints).

%! numbered_obstacles(+Index, +BBox, -Numbered) is det.
%  indexed_obstacles/3 as I-Footprint pairs, I the footprint's place in the indexed list. The
%  cells' entries are joined as they are, not collected by findall/3, which copied every
%  footprint it found: a push's sweep across a large scene meets hundreds of them.
numbered_obstacles(Index, BBox, Numbered) :-
    Index = index(_, _, _, Columns, _, Grid),
    cell_range(Index, BBox, CX0, CY0, CX1, CY1),
    rows_entries(CY0, CY1, CX0, CX1, Columns, Grid, Found, []),
    sort(1, @<, Found, Numbered).

%  rows_entries(+CY, +CY1, +CX0, +CX1, +Columns, +Grid, -Found, ?Rest): the entries of the
%  cells CX0..CX1 of the rows CY..CY1, as the difference list Found-Rest.
rows_entries(CY, CY1, _, _, _, _, Found, Found) :-
    CY > CY1, !.
rows_entries(CY, CY1, CX0, CX1, Columns, Grid, Found, Rest) :-
    row_entries(CX0, CX1, CY, Columns, Grid, Found, Found1),
    CYn is CY + 1,
    rows_entries(CYn, CY1, CX0, CX1, Columns, Grid, Found1, Rest).

row_entries(CX, CX1, _, _, _, Found, Found) :-
    CX > CX1, !.
row_entries(CX, CX1, CY, Columns, Grid, Found, Rest) :-
    Key is CY * Columns + CX + 1,
    arg(Key, Grid, Entries),
    append(Entries, Found1, Found),
    CXn is CX + 1,
    row_entries(CXn, CX1, CY, Columns, Grid, Found1, Rest).

%! push_travel(+Footprint, +Direction, +Index, +Workspace, -Travel, -StoppedBy) is det.
%
%  Footprint `fp(Body, Pose, Corners, BBox)` pushed along Direction travels Travel metres before
%  it meets an obstacle of Index (obstacle_index/3) or leaves Workspace; StoppedBy is
%  `body(Obstacle)` or `workspace_edge`. Of obstacles met at the same distance the first of
%  Index's order stops it; the workspace edge before them.
%
%  The sweep is searched in stretches, each twice as long as the one before, from one cell of
%  the index: an obstacle met within a stretch is in the cells of that stretch, so a contact
%  found up to a stretch's end is the first, and a push costs the cells up to its contact, not
%  all the cells to the workspace edge.
push_travel(Footprint, Direction, Index, Workspace, Travel, StoppedBy) :-
    Footprint = fp(_, Pose, _, _),
    pose_frame(Pose, Frame),
    frame_axis(Frame, Direction, Unit),
    unit_travel(Footprint, Unit, Index, Workspace, Travel, StoppedBy).

%! unit_travel(+Footprint, +Unit, +Index, +Workspace, -Travel, -StoppedBy) is det.
%  push_travel/6 along the world unit vector Unit = [UX, UY]: how a body pushed along by another
%  one moves, whatever its own frame.
unit_travel(fp(_, _, Corners, BBox), Unit, Index, Workspace, Travel, StoppedBy) :-
    contact_slop(Slop),
    exit_distance(Corners, Unit, Workspace, Edge),
    Index = index(_, _, Cell, _, _, _),
    Sweep = sweep(Corners, BBox, Unit, Slop, Index, Edge),
    stretches(Sweep, 0.0, Cell, best(Edge, 0, workspace_edge), best(Travel, _, StoppedBy)).

%! swept_bbox(+BBox, +Unit, +From, +To, -Swept) is det.
%  The bounding box of BBox moved along Unit by any distance from From to To.
swept_bbox(BBox, Unit, From, To, Swept) :-
    stretch_bbox(BBox, Unit, From, To, Swept).

stretches(Sweep, From, Stretch, Best0, Best) :-
    Sweep = sweep(Corners, BBox, Unit, Slop, Index, Edge),
    To is min(From + Stretch, Edge),
    stretch_bbox(BBox, Unit, From, To, Part),
    numbered_obstacles(Index, Part, Obstacles),
    Best0 = best(Distance0, _, _),
    stretch_bbox(BBox, Unit, 0.0, Distance0, Reach0),
    foldl(nearer_contact(Corners, BBox, Unit, Slop), Obstacles, Best0-Reach0, Best1-_),
    Best1 = best(Distance, _, _),
    (   ( Distance =< To ; To >= Edge )
    ->  Best = Best1
    ;   Longer is 2 * Stretch,
        stretches(Sweep, To, Longer, Best1, Best)
    ).

%  stretch_bbox(+BBox, +Unit, +From, +To, -Part): the bounding box of BBox moved along Unit from
%  From to To.
stretch_bbox(bbox(X0, Y0, X1, Y1), [UX, UY], From, To, bbox(SX0, SY0, SX1, SY1)) :-
    AX is UX * From, AY is UY * From, BX is UX * To, BY is UY * To,
    SX0 is X0 + min(AX, BX), SX1 is X1 + max(AX, BX),
    SY0 is Y0 + min(AY, BY), SY1 is Y1 + max(AY, BY).

%  nearer_contact: the obstacle stops the push before the best so far, or as soon and first in
%  the index's order (tested only where Reach, the bounding box of the sweep up to the best so
%  far, meets its bounding box).
nearer_contact(Corners, BBox, Unit, Slop, I-fp(Obstacle, _, ObstacleCorners, ObstacleBBox),
               best(Best0, I0, By0)-Reach0, Best-Reach) :-
    (   bboxes_overlap(Reach0, ObstacleBBox),
        first_contact(Corners, Unit, ObstacleCorners, Slop, Distance),
        ( Distance < Best0 ; Distance =:= Best0, I < I0 )
    ->  Best = best(Distance, I, body(Obstacle)),
        stretch_bbox(BBox, Unit, 0.0, Distance, Reach)
    ;   Best = best(Best0, I0, By0),
        Reach = Reach0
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
