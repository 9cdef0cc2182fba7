<?xml version="1.0" encoding="ISO-8859-1"?>

<FDSNStationXML xmlns:iris="http://www.fdsn.org/xml/station/1/iris" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xmlns="http://www.fdsn.org/xml/station/1" schemaVersion="1.0" xsi:schemaLocation="http://www.fdsn.org/xml/station/1 http://www.fdsn.org/xml/station/fdsn-station-1.0.xsd">
 <Source>IRIS-DMC</Source>
 <Sender>IRIS-DMC</Sender>
 <Module>IRIS WEB SERVICE: fdsnws-station | version: 1.1.16</Module>
 <ModuleURI>https://service.iris.edu/fdsnws/station/1/query?location=00&amp;station=ULN&amp;network=IU&amp;level=response</ModuleURI>
 <Created>2015-08-06T20:48:33</Created>
 <Network code="IU" startDate="1988-01-01T00:00:00" endDate="2500-12-31T23:59:59" restrictedStatus="open">
  <Description>Global Seismograph Network (GSN - IRIS/USGS)</Description>
  <TotalNumberStations>265</TotalNumberStations>
  <SelectedNumberStations>3</SelectedNumberStations>
  <Station code="ULN" startDate="2013-09-29T00:00:00" endDate="2599-12-31T23:59:59" restrictedStatus="open" iris:alternateNetworkCodes="_GSN-BROADBAND,_REALTIME,_GSN,_FDSN-ALL,.UNRESTRICTED,_STS-1,_FDSN">
   <Latitude>47.8651</Latitude>
   <Longitude>107.0532</Longitude>
   <Elevation>1610.0</Elevation>
   <Site>
    <Name>Ulaanbaatar, Mongolia</Name>
   </Site>
   <CreationDate>1994-10-31T00:00:00</CreationDate>
   <TotalNumberChannels>42</TotalNumberChannels>
   <SelectedNumberChannels>12</SelectedNumberChannels>
   <Channel locationCode="00" startDate="2013-09-29T00:00:00" restrictedStatus="open" endDate="2599-12-31T23:59:59" code="LH1">
    <Latitude>47.8651</Latitude>
    <Longitude>107.0532</Longitude>
    <Elevation>1610.0</Elevation>
    <Depth>0.0</Depth>
    <Azimuth>0.0</Azimuth>
    <Dip>0.0</Dip>
    <Type>CONTINUOUS</Type>
    <Type>GEOPHYSICAL</Type>
    <SampleRate>1.0</SampleRate>
    <ClockDrift>0.0</ClockDrift>
    <Sensor>
     <Description>Streckeisen STS-1VBB w/E300</Description>
    </Sensor>
    <Response>
     <InstrumentSensitivity>
      <Value>3.39571E9</Value>
      <Frequency>0.05</Frequency>
      <InputUnits>
       <Name>M/S</Name>
       <Description>Velocity in Meters Per Second</Description>
      </InputUnits>
      <OutputUnits>
       <Name>COUNTS</Name>
       <Description>Digital Counts</Description>
      </OutputUnits>
     </InstrumentSensitivity>
     <Stage number="1">
      <PolesZeros>
       <InputUnits>
        <Name>M/S</Name>
        <Description>Velocity in Meters Per Second</Description>
       </InputUnits>
       <OutputUnits>
        <Name>V</Name>
        <Description>Volts</Description>
       </OutputUnits>
       <PzTransferFunctionType>LAPLACE (RADIANS/SECOND)</PzTransferFunctionType>
       <NormalizationFactor>3941.87</NormalizationFactor>
       <NormalizationFrequency>0.05</NormalizationFrequency>
       <Zero number="0">
        <Real plusError="0" minusError="0">0</Real>
        <Imaginary plusError="0" minusError="0">0</Imaginary>
       </Zero>
       <Zero number="1">
        <Real plusError="0" minusError="0">0</Real>
        <Imaginary plusError="0" minusError="0">0</Imaginary>
       </Zero>
       <Zero number="2">
        <Real plusError="0" minusError="0">-0.0340264</Real>
        <Imaginary plusError="0" minusError="0">0</Imaginary>
       </Zero>
       <Zero number="3">
        <Real plusError="0" minusError="0">-0.0340264</Real>
        <Imaginary plusError="0" minusError="0">0</Imaginary>
       </Zero>
       <Pole number="0">
        <Real plusError="0" minusError="0">-0.0148311</Real>
        <Imaginary plusError="0" minusError="0">0.01234</Imaginary>
       </Pole>
       <Pole number="1">
        <Real plusError="0" minusError="0">-0.0148311</Real>
        <Imaginary plusError="0" minusError="0">-0.01234</Imaginary>
       </Pole>
       <Pole number="2">
        <Real plusError="0" minusError="0">-0.0374834</Real>
        <Imaginary plusError="0" minusError="0">0</Imaginary>
       </Pole>
       <Pole number="3">
        <Real plusError="0" minusError="0">-0.0217569</Real>
        <Imaginary plusError="0" minusError="0">0</Imaginary>
       </Pole>
       <Pole number="4">
        <Real plusError="0" minusError="0">-39.18</Real>
        <Imaginary plusError="0" minusError="0">49.12</Imaginary>
       </Pole>
       <Pole number="5">
        <Real plusError="0" minusError="0">-39.18</Real>
        <Imaginary plusError="0" minusError="0">-49.12</Imaginary>
       </Pole>
      </PolesZeros>
      <StageGain>
       <Value>2024.0</Value>
       <Frequency>0.05</Frequency>
      </StageGain>
     </Stage>
     <Stage number="2">
      <Coefficients>
       <InputUnits>
        <Name>V</Name>
        <Description>Volts</Description>
       </InputUnits>
       <OutputUnits>
        <Name>COUNTS</Name>
        <Description>Digital Counts</Description>
       </OutputUnits>
       <CfTransferFunctionType>DIGITAL</CfTransferFunctionType>
      </Coefficients>
      <Decimation>
       <InputSampleRate>1.0</InputSampleRate>
       <Factor>1</Factor>
       <Offset>0</Offset>
       <Delay>0.0</Delay>
       <Correction>0.0</Correction>
      </Decimation>
      <StageGain>
       <Value>1677720.0</Value>
       <Frequency>0.0</Frequency>
      </StageGain>
     </Stage>
     <Stage number="3">
      <Coefficients>
       <InputUnits>
        <Name>COUNTS</Name>
        <Description>Digital Counts</Description>
       </InputUnits>
       <OutputUnits>
        <Name>COUNTS</Name>
        <Description>Digital Counts</Description>
       </OutputUnits>
       <CfTransferFunctionType>DIGITAL</CfTransferFunctionType>
       <Numerator plusError="0" minusError="0">0.000000000000000121993</Numerator>
       <Numerator plusError="0" minusError="0">0.000000000316192</Numerator>
       <Numerator plusError="0" minusError="0">-0.0000000431465</Numerator>
       <Numerator plusError="0" minusError="0">-0.000000563556</Numerator>
       <Numerator plusError="0" minusError="0">-0.000126701</Numerator>
       <Numerator plusError="0" minusError="0">0.00365814</Numerator>
       <Numerator plusError="0" minusError="0">0.000167531</Numerator>
       <Numerator plusError="0" minusError="0">-0.00540451</Numerator>
       <Numerator plusError="0" minusError="0">0.0127861</Numerator>
       <Numerator plusError="0" minusError="0">-0.0180357</Numerator>
       <Numerator plusError="0" minusError="0">0.0147312</Numerator>
       <Numerator plusError="0" minusError="0">0.00322694</Numerator>
       <Numerator plusError="0" minusError="0">-0.0385969</Numerator>
       <Numerator plusError="0" minusError="0">0.0888353</Numerator>
       <Numerator plusError="0" minusError="0">-0.148243</Numerator>
       <Numerator plusError="0" minusError="0">0.217766</Numerator>
       <Numerator plusError="0" minusError="0">0.809914</Numerator>
       <Numerator plusError="0" minusError="0">0.124596</Numerator>
       <Numerator plusError="0" minusError="0">-0.123041</Numerator>
       <Numerator plusError="0" minusError="0">0.0889975</Numerator>
       <Numerator plusError="0" minusError="0">-0.0485016</Numerator>
       <Numerator plusError="0" minusError="0">0.0142591</Numerator>
       <Numerator plusError="0" minusError="0">0.00689639</Numerator>
       <Numerator plusError="0" minusError="0">-0.0144434</Numerator>
       <Numerator plusError="0" minusError="0">0.0124286</Numerator>
       <Numerator plusError="0" minusError="0">-0.00656873</Numerator>
       <Numerator plusError="0" minusError="0">0.00152204</Numerator>
       <Numerator plusError="0" minusError="0">0.00314209</Numerator>
       <Numerator plusError="0" minusError="0">0.0000365627</Numerator>
       <Numerator plusError="0" minusError="0">-0.00000215299</Numerator>
       <Numerator plusError="0" minusError="0">-0.000000259783</Numerator>
      </Coefficients>
      <Decimation>
       <InputSampleRate>1.0</InputSampleRate>
       <Factor>1</Factor>
       <Offset>0</Offset>
       <Delay>15.93</Delay>
       <Correction>15.93</Correction>
      </Decimation>
      <StageGain>
       <Value>1.0</Value>
       <Frequency>0.0</Frequency>
      </StageGain>
     </Stage>
    </Response>
   </Channel>
  </Station>
 </Network>
</FDSNStationXML>
