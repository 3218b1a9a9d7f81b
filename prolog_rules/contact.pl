:- module(contact,
    [ contact_faces/3,         % +Scene, +Footprint, -Faces
      contact_allowed/5,       % +Scene, +Footprint, +Faces, +X, +Y
      contact_wedge/1          % -Metres
    ]).
/** <module> Where the robot may touch a movable body: the contact rule of VALIDITYCHECKER

The paper allows contact with a movable body only from its active mRegions, and an mRegion is
inactive when any other body overlaps it. Among many bodies close together that forbids what the
physics does: a box whose face-mRegions are occupied by movable neighbours is still pushed, by
wedging between it and the neighbour, by pushing the neighbour along (a chain), or corner first,
which also turns it. Knowledge should prune only what it can prove useless or impossible.

So here the robot may touch a movable body from the mRegion of each of its *contact faces*: the
push directions whose axis the body allows (abstract knowledge K: a cart is pushed along its
length only) and beside whose face the robot can get: the region beside the face, inside the
workspace, that no body occupies that no push can move (fixed, too heavy or jammed), as deep as
the robot is wide less how far the push can carry the body away (its travel against what never
moves), and at least contact_wedge/1. So a face flush against a wall is no face to push, nor
one whose wall is nearer than the robot's width when the body cannot give way (a box in a door
between its jambs); but one whose wall leaves less than the robot's width while the body can
give the rest is one: the robot wedges in, pushing the body away from the wall. Movable
occupants do not count: they give way too.
Between two adjacent contact faces, the corner square is allowed too: a push there is a push
along both. This departs from the paper's rule where bodies occupy an mRegion and leave room
beside the face (the paper forbids, this allows) and at corners (the paper forbids, this allows
between two faces it allows); the mRegions, their activity and the classes of κ stay the
paper's (mregions.pl, classification.pl).

Contact faces depend on the body's pose and on the bodies that never move: not on the other
movable bodies, so a validity check needs the touched body's pose alone.
*/

:- set_prolog_flag(optimise, true).

:- use_module(library(lists)).
:- use_module(scene_kb).
:- use_module(mregions).
:- use_module(classification).
:- use_module(push_effects).
:- use_module(rectangles).

%! contact_faces(+Scene, +Footprint, -Faces:list) is det.
%
%  The contact faces (push directions, in the order of mregions:push_direction/1) of the movable
%  body of Footprint `fp(Body, Pose, Corners, BBox)` at its pose: see the module header.
contact_faces(Scene, Footprint, Faces) :-
    mregion_reach(Scene, Footprint, Around),
    travel_obstacles(Scene, Index),
    indexed_obstacles(Index, Around, Static),
    pose_travels(Scene, Footprint, Travels),
    mregion_depth(Scene, Full),
    contact_wedge(Least),
    findall(D, ( nth1(I, Travels, Travel-_),
                 nth1(I, ['+x', '-x', '+y', '-y'], D),
                 Depth is max(Least, Full - Travel),
                 face_region(Scene, Footprint, Static, D, Depth, mregion(D, _, true, _, _)) ),
            Faces).

%! contact_wedge(-Metres) is det.
%  The room beside a face below which the robot cannot get at it: twice the contact slop.
contact_wedge(Gap) :-
    contact_slop(Slop),
    Gap is 2 * Slop.

%! contact_allowed(+Scene, +Footprint, +Faces, +X, +Y) is semidet.
%
%  The robot's reference point (X, Y) lies where the body of Footprint may be touched from, given
%  its contact faces Faces: within the mRegions' depth (mregion_depth/2) of the body, beside a face in
%  Faces, or beside a corner between two faces in Faces (boundaries within rectangles:eps/1).
contact_allowed(Scene, fp(Body, pose(BX, BY, Yaw), _, _), Faces, X, Y) :-
    body_size(Scene, Body, SX, SY),
    mregion_depth(Scene, Depth),
    eps(E),
    C is cos(Yaw), S is sin(Yaw),
    DX is X - BX, DY is Y - BY,
    LX is C*DX + S*DY, LY is C*DY - S*DX,
    HX is SX / 2, HY is SY / 2,
    abs(LX) =< HX + Depth + E,
    abs(LY) =< HY + Depth + E,
    side(LX, HX, E, '+x', '-x', FaceX),
    side(LY, HY, E, '+y', '-y', FaceY),
    \+ ( FaceX == none, FaceY == none ),
    ( FaceX == none -> true ; memberchk(FaceX, Faces) ),
    ( FaceY == none -> true ; memberchk(FaceY, Faces) ).

%  side(+L, +H, +E, +Low, +High, -Face): the push direction of the face the point at L (body
%  frame, along one axis) stands beside: Low beyond the body's low side (a push toward +), High
%  beyond its high side, `none` between.
side(L, H, E, Low, _, Low) :- L < -H - E, !.
side(L, H, E, _, High, High) :- L > H + E, !.
side(_, _, _, _, _, none).
