"""The world a plan is made in: arenas (polygons and maps), where the place cells sit in them,
costly regions, and scenarios, with their checks and the record options they declare. What each
wing may import is in wavewarp/layers.py."""
