<?xml version="1.0" encoding="UTF-8"?>
<!-- A skewed crossroads with a traffic light, its west road changing shape once (node W: two roads,
     folded into one by the importer). example.net.xml is made from this and example.edg.xml by
     netconvert with node-files example.nod.xml, edge-files example.edg.xml and
     no-turnarounds true (SUMO 1.29; the command line is in tests/network/test_sumo.py) -->
<nodes>
  <node id="C" x="0" y="0" type="traffic_light"/>
  <node id="N" x="-60" y="190"/>
  <node id="E" x="200" y="20"/>
  <node id="S" x="40" y="-200"/>
  <node id="W" x="-200" y="-30"/>
  <node id="W2" x="-400" y="-10"/>
</nodes>
