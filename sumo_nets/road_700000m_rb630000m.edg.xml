<edges>
  <edge from="p0" to="p1" id="upstream" numLanes="1" speed="100.00" length="630000.00" />
  <edge from="p1" to="p2" id="rubberneck" numLanes="1" speed="100.00" length="300.00" />
  <edge from="p2" to="p3" id="downstream" numLanes="1" speed="100.00" length="69710.00" />
</edges>
