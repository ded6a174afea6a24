<?xml version="1.0" encoding="UTF-8"?>
<edges>
  <edge id="N_in" from="N" to="C" numLanes="2" speed="13.89"/>
  <edge id="N_out" from="C" to="N" numLanes="2" speed="13.89"/>
  <edge id="E_in" from="E" to="C" numLanes="2" speed="13.89"/>
  <edge id="E_out" from="C" to="E" numLanes="2" speed="13.89"/>
  <edge id="S_in" from="S" to="C" numLanes="2" speed="13.89"/>
  <edge id="S_out" from="C" to="S" numLanes="2" speed="13.89"/>
  <edge id="W_in" from="W" to="C" numLanes="2" speed="13.89"/>
  <edge id="W_out" from="C" to="W" numLanes="2" speed="13.89"/>
  <edge id="W2_in" from="W2" to="W" numLanes="2" speed="11.11"/>
  <edge id="W2_out" from="W" to="W2" numLanes="2" speed="11.11"/>
</edges>
