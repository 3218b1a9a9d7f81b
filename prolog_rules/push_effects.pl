:- module(push_effects,
    [ push_travel/6,           % +Footprint, +Direction, +Obstacles, +Workspace, -Travel, -StoppedBy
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
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(apply)).
:- use_module(rectangles).

%! min_travel(-Metres) is det.
%  The least travel that makes a push useful.
min_travel(0.01).

%! push_travel(+Footprint, +Direction, +Obstacles, +Workspace, -Travel, -StoppedBy) is det.
%
%  Footprint `fp(Body, Pose, Corners, BBox)` (mregions:footprints/3) pushed along Direction
%  travels Travel metres before it meets one of Obstacles (footprints) or leaves Workspace
%  (`bbox(XMin, YMin, XMax, YMax)`); StoppedBy is `body(Obstacle)` or `workspace_edge`.
push_travel(fp(_, Pose, Corners, BBox), Direction, Obstacles, Workspace, Travel, StoppedBy) :-
    pose_frame(Pose, Frame),
    frame_axis(Frame, Direction, Unit),
    contact_slop(Slop),
    exit_distance(Corners, Unit, Workspace, Edge),
    swept_bbox(BBox, Unit, Edge, Sweep),
    foldl(nearer_contact(Corners, Unit, Sweep, Slop), Obstacles,
          Edge-workspace_edge, Travel-StoppedBy).

%  swept_bbox(+BBox, +Unit, +Distance, -Sweep): the bounding box of BBox moved along Unit from 0
%  to Distance, the only place an obstacle can stop the push.
swept_bbox(bbox(X0, Y0, X1, Y1), [UX, UY], D, bbox(SX0, SY0, SX1, SY1)) :-
    DX is UX * D, DY is UY * D,
    SX0 is X0 + min(0.0, DX), SX1 is X1 + max(0.0, DX),
    SY0 is Y0 + min(0.0, DY), SY1 is Y1 + max(0.0, DY).

nearer_contact(Corners, Unit, Sweep, Slop, fp(Obstacle, _, ObstacleCorners, ObstacleBBox),
               Best0-By0, Best-By) :-
    (   bboxes_overlap(Sweep, ObstacleBBox),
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
